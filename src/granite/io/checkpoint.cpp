#include "granite/io/checkpoint.hpp"

#include <fmt/format.h>
#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <optional>
#include <string>

#include "granite/io/files.hpp"

namespace granite::io {

namespace {
constexpr char magic[8] = {'G', 'R', 'N', 'T', 'C', 'K', 'P', 'T'};
}  // namespace

void write_checkpoint(const std::filesystem::path& file, std::uint64_t fingerprint, const std::string& payload) {
  BinaryWriter w;
  for (char c : magic) w.put(c);
  w.put(checkpoint_version);
  w.put(fingerprint);
  w.put<std::uint64_t>(payload.size());
  BinaryWriter tail;
  tail.put(fnv1a(payload));
  write_file_atomically(file, {w.bytes(), payload, tail.bytes()}, "write the checkpoint", true);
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
  const std::size_t header = sizeof magic + sizeof(std::uint32_t) + 2 * sizeof(std::uint64_t);
  std::string bytes(header, '\0');
  if (!in.read(bytes.data(), static_cast<std::streamsize>(header)) || std::memcmp(bytes.data(), magic, sizeof magic) != 0)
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
  if (size > on_disk || on_disk != header + size + sizeof(std::uint64_t))
    throw CheckpointError(fmt::format("{}: the checkpoint is truncated or padded ({} bytes, its header says {})", file.string(),
                                      on_disk, size > on_disk ? std::string("more") : std::to_string(header + size + sizeof(std::uint64_t))));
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
