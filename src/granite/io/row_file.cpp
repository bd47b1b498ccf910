#include "granite/io/row_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>

#include "granite/core/binary.hpp"

namespace granite::io {

RowFile::RowFile(const std::filesystem::path& file, std::string_view header) : file_(file) {
  fd_ = ::open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) throw_output_error(file, "create the file", errno);
  write(std::string(header) + "\n");
}

RowFile::RowFile(const std::filesystem::path& file, const FileExtent& extent) : file_(file), extent_(extent) {
  fd_ = ::open(file.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd_ < 0) throw_output_error(file, "open the file to continue it", errno);
  if (::ftruncate(fd_, static_cast<off_t>(extent.bytes)) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw_output_error(file, "cut the file back to the checkpoint's rows", error);
  }
}

RowFile::~RowFile() {
  if (fd_ >= 0) ::close(fd_);
}

void RowFile::write(std::string_view rows) {
  std::string_view left = rows;
  while (!left.empty()) {
    const ssize_t n = ::write(fd_, left.data(), left.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int error = errno;
      // No partial row at the end of the file: back to the last whole one (if even that fails,
      // the resume check still finds the checkpoint's rows intact before the partial one).
      [[maybe_unused]] const int cut = ::ftruncate(fd_, static_cast<off_t>(extent_.bytes));
      throw_output_error(file_, "write a row (the file ends at its last whole row)", error);
    }
    left.remove_prefix(static_cast<std::size_t>(n));
  }
  extent_.bytes += rows.size();
  extent_.hash = fnv1a(rows, extent_.hash);
}

}  // namespace granite::io
