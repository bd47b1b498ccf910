#pragma once
// An append-only text file of whole rows (the CSV outputs). Each write goes to the kernel at once
// and is all or nothing: when the system refuses part of it (disk full), the file is cut back to
// its last whole row and OutputError names the file. A killed run leaves complete rows only; a
// resumed run cuts the file back to a checkpoint's extent (verified first, io/files.hpp) and
// appends. The extent (bytes and hash so far) is kept as rows are written, for checkpoints.
#include <filesystem>
#include <string_view>

#include "granite/io/files.hpp"

namespace granite::io {

class RowFile {
 public:
  RowFile(const std::filesystem::path& file, std::string_view header);  // a new file
  // Continue a file whose first extent.bytes bytes verify_extent has accepted; never grows it.
  RowFile(const std::filesystem::path& file, const FileExtent& extent);
  ~RowFile();
  RowFile(const RowFile&) = delete;
  RowFile& operator=(const RowFile&) = delete;

  void write(std::string_view rows);
  const FileExtent& extent() const { return extent_; }

 private:
  std::filesystem::path file_;
  int fd_ = -1;
  FileExtent extent_;
};

}  // namespace granite::io
