#pragma once
// Running out of memory as an error with a size, not an abort: the machine's physical memory for
// checks made before a large allocation, and the error the command line reports (exit 2).
#include <unistd.h>

#include <cstdint>
#include <stdexcept>

namespace granite {

struct OutOfMemory : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline std::uint64_t physical_memory_bytes() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) : UINT64_MAX;
}

// Peak bytes a run holds per sphere, with margin: about 530-720 measured in the engine
// (bench/README.md) plus the case's particle list while the world is built.
inline constexpr std::uint64_t peak_bytes_per_sphere = 1000;

}  // namespace granite
