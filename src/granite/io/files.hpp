#pragma once
// Writing output files so that a failure never goes unnoticed and never leaves half a file: every
// error names the file, what was being written and the system's reason (no space left on device,
// read-only file system, ...). Whole files go to a temporary beside the target and are renamed
// over it only once complete; the temporary is removed on failure.
#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <stdexcept>
#include <string>
#include <string_view>

namespace granite::io {

// The environment refused an output (disk full, read-only, not a directory): exit 2.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "FILE: cannot WHAT: REASON" from errno.
[[noreturn]] void throw_output_error(const std::filesystem::path& file, std::string_view what, int error);

// Writes `bytes` to `file` through FILE.tmp and a rename. `durable` adds an fsync of the file
// before the rename and of the directory after it (checkpoints: complete after a power cut too).
void write_file_atomically(const std::filesystem::path& file, std::string_view bytes, std::string_view what,
                           bool durable = false);
// The same for a file made of parts, written one after the other (no copy of them joined).
void write_file_atomically(const std::filesystem::path& file, std::initializer_list<std::string_view> parts,
                           std::string_view what, bool durable = false);

// create_directories, with OutputError naming the directory and the reason on failure.
void create_output_directories(const std::filesystem::path& directory);

// The number of bytes and the FNV-1a hash of a file's first bytes, as a resumed run checks them.
struct FileExtent {
  std::uint64_t bytes = 0;
  std::uint64_t hash = 14695981039346656037ull;  // FNV-1a of nothing
};

// Checks that `file` is a regular file whose first extent.bytes bytes hash to extent.hash;
// throws CheckpointError naming the file and what is wrong (missing, not a regular file, shorter
// than the checkpoint expects, changed).
void verify_extent(const std::filesystem::path& file, const FileExtent& extent);

}  // namespace granite::io
