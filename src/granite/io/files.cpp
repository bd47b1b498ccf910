#include "granite/io/files.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <vector>

#include "granite/core/binary.hpp"

namespace granite::io {

namespace {

bool write_all(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
  }
  return true;
}

}  // namespace

void throw_output_error(const std::filesystem::path& file, std::string_view what, int error) {
  throw OutputError(fmt::format("{}: cannot {}: {}", file.string(), what, std::strerror(error)));
}

void write_file_atomically(const std::filesystem::path& file, std::string_view bytes, std::string_view what, bool durable) {
  write_file_atomically(file, {bytes}, what, durable);
}

void write_file_atomically(const std::filesystem::path& file, std::initializer_list<std::string_view> parts,
                           std::string_view what, bool durable) {
  const std::filesystem::path temporary = file.string() + ".tmp";
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw_output_error(temporary, what, errno);
  const bool written = std::all_of(parts.begin(), parts.end(), [fd](std::string_view part) { return write_all(fd, part); }) &&
                       (!durable || ::fsync(fd) == 0);
  const int error = errno;
  if (::close(fd) != 0 || !written) {
    ::unlink(temporary.c_str());
    throw_output_error(temporary, what, written ? errno : error);
  }
  if (::rename(temporary.c_str(), file.c_str()) != 0) {
    const int rename_error = errno;
    ::unlink(temporary.c_str());
    throw_output_error(file, what, rename_error);
  }
  if (durable) {
    const std::filesystem::path parent = file.parent_path().empty() ? "." : file.parent_path();
    const int dir = ::open(parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir >= 0) ::fsync(dir), ::close(dir);
  }
}

void create_output_directories(const std::filesystem::path& directory) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec) throw OutputError(fmt::format("{}: cannot create the directory: {}", directory.string(), ec.message()));
  if (!std::filesystem::is_directory(directory, ec))
    throw OutputError(fmt::format("{}: cannot create the directory: a file of that name is in the way", directory.string()));
}

void verify_extent(const std::filesystem::path& file, const FileExtent& extent) {
  struct stat st{};
  if (::stat(file.c_str(), &st) != 0)
    throw CheckpointError(fmt::format("{}: {}; the checkpoint continues this file (restore it, or start the run afresh)",
                                      file.string(), std::strerror(errno)));
  if (!S_ISREG(st.st_mode))
    throw CheckpointError(fmt::format("{}: not a regular file; the checkpoint continues a file here", file.string()));
  if (static_cast<std::uint64_t>(st.st_size) < extent.bytes)
    throw CheckpointError(fmt::format("{}: holds {} bytes, the checkpoint continues it after byte {}: the file was cut or "
                                      "replaced (restore it, or start the run afresh)",
                                      file.string(), st.st_size, extent.bytes));
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw CheckpointError(fmt::format("{}: cannot read: {}", file.string(), std::strerror(errno)));
  std::vector<char> buffer(1 << 20);
  std::uint64_t hash = FileExtent{}.hash, left = extent.bytes;
  while (left > 0) {
    const ssize_t n = ::read(fd, buffer.data(), std::min<std::uint64_t>(left, buffer.size()));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      throw CheckpointError(fmt::format("{}: cannot read: {}", file.string(), n < 0 ? std::strerror(errno) : "unexpected end"));
    }
    hash = fnv1a(std::string_view(buffer.data(), static_cast<std::size_t>(n)), hash);
    left -= static_cast<std::uint64_t>(n);
  }
  ::close(fd);
  if (hash != extent.hash)
    throw CheckpointError(fmt::format("{}: its first {} bytes are not those the checkpoint was written after: the file was "
                                      "edited or replaced (restore it, or start the run afresh)",
                                      file.string(), extent.bytes));
}

}  // namespace granite::io
