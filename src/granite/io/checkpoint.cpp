#include "granite/io/checkpoint.hpp"

#include <fmt/format.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>

#include "granite/io/files.hpp"

namespace granite::io {

namespace {
constexpr char magic[8] = {'G', 'R', 'N', 'T', 'C', 'K', 'P', 'T'};
constexpr std::size_t header_bytes = sizeof magic + sizeof(std::uint32_t) + 2 * sizeof(std::uint64_t);
// The payload goes to the file in pieces of this many bytes, and is read back so for its checksum.
constexpr std::size_t piece_bytes = std::size_t{8} << 20;
}  // namespace

CheckpointWriter::CheckpointWriter(const std::filesystem::path& file, std::uint64_t fingerprint)
    : file_(file, "write the checkpoint", true), sink_(file_), payload_(sink_, piece_bytes) {
  BinaryWriter header;
  for (char c : magic) header.put(c);
  header.put(checkpoint_version);
  header.put(fingerprint);
  header.put<std::uint64_t>(0);  // the payload's size, set by commit
  file_.write(header.bytes());
}

void CheckpointWriter::Sink::patch(std::uint64_t offset, std::string_view bytes) { file_.write_at(header_bytes + offset, bytes); }

void CheckpointWriter::commit() {
  payload_.flush();
  const std::uint64_t size = payload_.size();
  file_.write_at(header_bytes - sizeof size, {reinterpret_cast<const char*>(&size), sizeof size});
  std::uint64_t checksum = fnv1a({});
  for (std::uint64_t at = 0; at < size; at += piece_bytes)
    checksum = fnv1a(file_.read_at(header_bytes + at, static_cast<std::size_t>(std::min<std::uint64_t>(piece_bytes, size - at))),
                     checksum);
  file_.write({reinterpret_cast<const char*>(&checksum), sizeof checksum});
  file_.commit();
}

namespace {
std::string read_payload(const std::filesystem::path& file, std::optional<std::uint64_t> fingerprint) {
  // Only a regular file, read no further than its header says (not a device, a directory or a
  // link to /dev/zero read without bound).
  struct stat st{};
  if (::stat(file.c_str(), &st) != 0)
    throw CheckpointError(fmt::format("{}: no checkpoint to resume from ({})", file.string(), std::strerror(errno)));
  if (!S_ISREG(st.st_mode)) throw CheckpointError(fmt::format("{}: not a regular file, so not a checkpoint", file.string()));
  std::ifstream in(file, std::ios::binary);
  if (!in) throw CheckpointError(fmt::format("{}: cannot read the checkpoint", file.string()));
  std::string bytes(header_bytes, '\0');
  if (!in.read(bytes.data(), static_cast<std::streamsize>(header_bytes)) || std::memcmp(bytes.data(), magic, sizeof magic) != 0)
    throw CheckpointError(fmt::format("{}: not a Granite checkpoint", file.string()));
  BinaryReader r(std::string_view(bytes).substr(sizeof magic));
  const auto version = r.get<std::uint32_t>();
  if (version != checkpoint_version)
    throw CheckpointError(fmt::format("{}: checkpoint format version {}; this Granite reads version {}", file.string(), version,
                                      checkpoint_version));
  if (const auto written = r.get<std::uint64_t>(); fingerprint && written != *fingerprint)
    throw CheckpointError(fmt::format("{}: the checkpoint belongs to another case (the case file, or its --set overrides, are "
                                      "not those the run started from: resume with the same case file and the same --set options)",
                                      file.string()));
  const auto size = r.get<std::uint64_t>();
  const auto on_disk = static_cast<std::uint64_t>(st.st_size);
  if (size > on_disk || on_disk != header_bytes + size + sizeof(std::uint64_t))
    throw CheckpointError(
        fmt::format("{}: the checkpoint is truncated or padded ({} bytes, its header says {})", file.string(), on_disk,
                    size > on_disk ? std::string("more") : std::to_string(header_bytes + size + sizeof(std::uint64_t))));
  std::string payload(size, '\0');
  std::uint64_t checksum = 0;
  if (!in.read(payload.data(), static_cast<std::streamsize>(size)) || !in.read(reinterpret_cast<char*>(&checksum), sizeof checksum))
    throw CheckpointError(fmt::format("{}: the checkpoint could not be read whole", file.string()));
  if (checksum != fnv1a(payload)) throw CheckpointError(fmt::format("{}: the checkpoint is corrupt (checksum mismatch)", file.string()));
  return payload;
}
}  // namespace

std::string read_checkpoint(const std::filesystem::path& file, std::uint64_t fingerprint) { return read_payload(file, fingerprint); }

std::string read_checkpoint_of_any_case(const std::filesystem::path& file) { return read_payload(file, std::nullopt); }

}  // namespace granite::io
