#include "granite/io/files.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>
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

AtomicFile::AtomicFile(std::filesystem::path file, std::string what, bool durable)
    : file_(std::move(file)), temporary_(file_.string() + ".tmp"), what_(std::move(what)), durable_(durable) {
  fd_ = ::open(temporary_.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw_output_error(temporary_, what_, errno);
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) ::close(fd_), ::unlink(temporary_.c_str());
}

void AtomicFile::fail(int error) {
  ::close(fd_), fd_ = -1;
  ::unlink(temporary_.c_str());
  throw_output_error(temporary_, what_, error);
}

void AtomicFile::write(std::string_view bytes) {
  if (!write_all(fd_, bytes)) fail(errno);
}

void AtomicFile::write_at(std::uint64_t offset, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::pwrite(fd_, bytes.data(), bytes.size(), static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(n < 0 ? errno : EIO);
    bytes.remove_prefix(static_cast<std::size_t>(n)), offset += static_cast<std::uint64_t>(n);
  }
}

std::string AtomicFile::read_at(std::uint64_t offset, std::size_t size) const {
  std::string bytes(size, '\0');
  for (std::size_t done = 0; done < size;) {
    const ssize_t n = ::pread(fd_, bytes.data() + done, size - done, static_cast<off_t>(offset + done));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw_output_error(temporary_, what_, n < 0 ? errno : EIO);
    done += static_cast<std::size_t>(n);
  }
  return bytes;
}

void AtomicFile::commit() {
  if (durable_ && ::fsync(fd_) != 0) fail(errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) {
    const int error = errno;
    ::unlink(temporary_.c_str());
    throw_output_error(temporary_, what_, error);
  }
  if (::rename(temporary_.c_str(), file_.c_str()) != 0) {
    const int rename_error = errno;
    ::unlink(temporary_.c_str());
    throw_output_error(file_, what_, rename_error);
  }
  if (durable_) {
    const std::filesystem::path parent = file_.parent_path().empty() ? "." : file_.parent_path();
    const int dir = ::open(parent.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dir >= 0) ::fsync(dir), ::close(dir);
  }
}

void write_file_atomically(const std::filesystem::path& file, std::string_view bytes, std::string_view what, bool durable) {
  AtomicFile out(file, std::string(what), durable);
  out.write(bytes);
  out.commit();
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
