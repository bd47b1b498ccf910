#pragma once
// Checkpoint files: versioned, checksummed, written atomically (io/files.hpp: temporary file,
// fsync, rename, fsync of the directory), so a checkpoint on disk is always a complete one.
// Layout: "GRNTCKPT" | u32 format version | u64 case fingerprint | u64 payload size | payload |
// u64 FNV-1a checksum of the payload. The fingerprint (FNV-1a of the case file's bytes) ties a
// checkpoint to the case it came from.
#include <cstdint>
#include <filesystem>
#include <string>

#include "granite/core/binary.hpp"
#include "granite/io/files.hpp"

namespace granite::io {

// 2: particle order, ids and materials (spatial sort); 3: 12-byte pair keys, particle records;
// 4: the output files' extents (bytes and hash) instead of their sizes; the whole neighbour lists
// and their rebuild state; 5: the Mindlin laws' history holds the last limit and stiffness, and mindlin-mdr;
// 6: contact histories field by field under the law's name and each field's tag (history_table.hpp);
// tracked particles by id; 7: VTK snapshots listed by their multiblock .vtm; 8: the simulation's
// part first, as the section a case may start from (engine/start_state.hpp), its lists one string;
// 11: each snapshot's pieces (an MPI run's ranks write it in pieces).
inline constexpr std::uint32_t checkpoint_version = 11;

// A checkpoint written as its payload is put (payload()), so that its writer never holds it
// whole (tens of GB at 10^8 spheres): the header goes first, then the payload as it comes; commit()
// sets the payload's size in the header, appends the checksum of the payload read back from the
// file and renames it into place. One not committed leaves no file.
class CheckpointWriter {
 public:
  CheckpointWriter(const std::filesystem::path& file, std::uint64_t case_fingerprint);
  BinaryWriter& payload() { return payload_; }
  void commit();

 private:
  class Sink final : public BinaryWriter::Sink {
   public:
    explicit Sink(AtomicFile& file) : file_(file) {}
    void write(std::string_view bytes) override { file_.write(bytes); }
    void patch(std::uint64_t offset, std::string_view bytes) override;

   private:
    AtomicFile& file_;
  };
  AtomicFile file_;
  Sink sink_;
  BinaryWriter payload_;
};
// The payload, after checking magic, version, fingerprint, size and checksum; CheckpointError
// with a message naming the file otherwise.
std::string read_checkpoint(const std::filesystem::path& file, std::uint64_t case_fingerprint);
// The same for a file read by any case: a run's final state.bin, or a checkpoint another case
// starts from ([packing] kind = "file").
std::string read_checkpoint_of_any_case(const std::filesystem::path& file);

}  // namespace granite::io
