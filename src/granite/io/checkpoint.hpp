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

namespace granite::io {

// 2: particle order, ids and materials (spatial sort); 3: 12-byte pair keys, particle records;
// 4: the output files' extents (bytes and hash) instead of their sizes; the whole neighbour lists
// and their rebuild state; 5: the Mindlin laws' history holds the last limit and stiffness, and mindlin-mdr;
// 6: contact histories field by field under the law's name and each field's tag (history_table.hpp);
// tracked particles by id; 7: VTK snapshots listed by their multiblock .vtm; 8: the simulation's
// part first, as the section a case may start from (engine/start_state.hpp), its lists one string;
// 11: each snapshot's pieces (an MPI run's ranks write it in pieces).
inline constexpr std::uint32_t checkpoint_version = 11;

void write_checkpoint(const std::filesystem::path& file, std::uint64_t case_fingerprint, const std::string& payload);
// The payload, after checking magic, version, fingerprint, size and checksum; CheckpointError
// with a message naming the file otherwise.
std::string read_checkpoint(const std::filesystem::path& file, std::uint64_t case_fingerprint);
// The same for a file read by any case: a run's final state.bin, or a checkpoint another case
// starts from ([packing] kind = "file").
std::string read_checkpoint_of_any_case(const std::filesystem::path& file);

}  // namespace granite::io
