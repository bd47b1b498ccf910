#pragma once
// Running out of memory as an error with a size, not an abort: the machine's physical memory for
// checks made before a large allocation, and the error the command line reports (exit 2).
#include <fmt/format.h>
#include <unistd.h>

#include <cstdint>
#include <new>
#include <stdexcept>
#include <string_view>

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

// Runs `allocate`, turning a failed allocation into OutOfMemory that names what was being made
// and how many bytes it asked for.
template <class Allocate>
void allocate_or_report(std::string_view what, std::uint64_t bytes, Allocate&& allocate) {
  try {
    allocate();
  } catch (const std::bad_alloc&) {
    throw OutOfMemory(fmt::format("{}: {:.4g} GB could not be allocated ({} bytes)", what, static_cast<double>(bytes) / 1e9, bytes));
  } catch (const std::length_error&) {
    throw OutOfMemory(fmt::format("{}: {} bytes is more than one array can hold", what, bytes));
  }
}

}  // namespace granite
