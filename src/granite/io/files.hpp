#pragma once
// Writing output files so that a failure never goes unnoticed and never leaves half a file: every
// error names the file, what was being written and the system's reason (no space left on device,
// read-only file system, ...). Whole files go to a temporary beside the target and are renamed
// over it only once complete; the temporary is removed on failure.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace granite::io {

// The environment refused an output (disk full, read-only, not a directory): exit 2.
struct OutputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "FILE: cannot WHAT: REASON" from errno.
[[noreturn]] void throw_output_error(const std::filesystem::path& file, std::string_view what, int error);

// A file that replaces `file` whole or not at all: its bytes go to FILE.tmp, which commit()
// renames over `file`; one not committed (a failure, an exception on the way) is removed.
// `durable` adds an fsync of the file before the rename and of the directory after it
// (checkpoints: complete after a power cut too). Every failure is an OutputError naming the file
// and `what`.
class AtomicFile {
 public:
  AtomicFile(std::filesystem::path file, std::string what, bool durable);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  void write(std::string_view bytes);                           // at the end
  void write_at(std::uint64_t offset, std::string_view bytes);  // over bytes written before
  std::string read_at(std::uint64_t offset, std::size_t size) const;
  void commit();

 private:
  std::filesystem::path file_, temporary_;
  std::string what_;
  bool durable_;
  int fd_ = -1;
  [[noreturn]] void fail(int error);
};

// A text file written as it is made: the caller appends to text() and calls flush_if_full() now
// and then, which sends the text on to the AtomicFile a megabyte at a time, so that a large
// output (a snapshot's gigabyte) costs a megabyte of memory, not its size.
class TextFile {
 public:
  TextFile(std::filesystem::path file, std::string what) : file_(std::move(file), std::move(what), false) {}
  std::string& text() { return text_; }
  void flush_if_full() {
    if (text_.size() >= piece_bytes) file_.write(text_), text_.clear();
  }
  void commit() { file_.write(text_), text_.clear(), file_.commit(); }

 private:
  static constexpr std::size_t piece_bytes = std::size_t{1} << 20;
  AtomicFile file_;
  std::string text_;
};

// Writes `bytes` to `file` through an AtomicFile.
void write_file_atomically(const std::filesystem::path& file, std::string_view bytes, std::string_view what,
                           bool durable = false);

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
