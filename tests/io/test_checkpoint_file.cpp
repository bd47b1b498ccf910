// A checkpoint is written as its payload is made (io/checkpoint.hpp): the writer sends its bytes on
// in pieces, and a string's size, set when the string ends, may fall in bytes already sent. The
// file must be the one an in-memory payload makes, byte for byte, and read back whole.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "granite/core/binary.hpp"
#include "granite/io/checkpoint.hpp"

namespace granite {
namespace {

// What a writer sends, with the patches applied.
class MemorySink final : public BinaryWriter::Sink {
 public:
  std::string bytes;
  int writes = 0, patches = 0;
  void write(std::string_view b) override { bytes.append(b), ++writes; }
  void patch(std::uint64_t offset, std::string_view b) override { bytes.replace(offset, b.size(), b), ++patches; }
};

// The same puts on any writer: numbers, an array larger than the spill, and a string written in
// place around them.
void put_sample(BinaryWriter& w) {
  w.put<std::uint32_t>(7);
  const std::uint64_t begun = w.begin_string();
  for (int k = 0; k < 40; ++k) w.put(1.5 * k);
  w.put(std::vector<double>(100, 2.25));
  w.put(std::string("end of the string"));
  w.end_string(begun);
  w.put<std::uint64_t>(99);
}

TEST(CheckpointFile, AWriterThatSpillsSendsTheBytesAnInMemoryWriterHolds) {
  BinaryWriter memory;
  put_sample(memory);
  for (const std::size_t spill : {std::size_t{1}, std::size_t{5}, std::size_t{64}, std::size_t{100000}}) {
    MemorySink sink;
    BinaryWriter spilling(sink, spill);
    put_sample(spilling);
    spilling.flush();
    EXPECT_EQ(sink.bytes, memory.bytes()) << "spill " << spill;
    EXPECT_EQ(spilling.size(), memory.bytes().size());
    if (spill < 64) {
      EXPECT_GT(sink.patches, 0) << "the string's size falls in bytes already sent";
    }
    if (spill < 100000) {
      EXPECT_GT(sink.writes, 2);
    }
  }
  // The string's size is what put(std::string) writes: the bytes read back as a string.
  BinaryReader in(memory.bytes());
  EXPECT_EQ(in.get<std::uint32_t>(), 7u);
  const std::string inner = in.get_string();
  EXPECT_EQ(inner.size(), 40 * sizeof(double) + sizeof(std::uint64_t) + 100 * sizeof(double) + sizeof(std::uint64_t) + 17);
  EXPECT_EQ(in.get<std::uint64_t>(), 99u);
  EXPECT_TRUE(in.done());
}

TEST(CheckpointFile, IsWrittenInPiecesAndReadsBackWhole) {
  const std::filesystem::path dir = std::filesystem::path(testing::TempDir()) / "granite-checkpoint-file";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  // Larger than a piece (8 MiB), so that the payload goes to the file in several writes and its
  // checksum is read back in several.
  std::string payload(20u << 20, '\0');
  for (std::size_t k = 0; k < payload.size(); ++k) payload[k] = static_cast<char>((k * 2654435761u) >> 13);
  {
    io::CheckpointWriter file(dir / "checkpoint.bin", 1234);
    BinaryWriter& w = file.payload();
    const std::uint64_t begun = w.begin_string();
    w.append(std::string_view(payload).substr(0, 3u << 20));
    for (std::size_t k = 3u << 20; k < payload.size(); k += 4096) w.append(std::string_view(payload).substr(k, 4096));
    w.end_string(begun);
    EXPECT_TRUE(std::filesystem::exists(dir / "checkpoint.bin.tmp"));
    EXPECT_FALSE(std::filesystem::exists(dir / "checkpoint.bin"));
    file.commit();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "checkpoint.bin.tmp"));
  BinaryWriter expected;
  expected.put(payload);
  EXPECT_EQ(io::read_checkpoint(dir / "checkpoint.bin", 1234), expected.bytes());
  EXPECT_EQ(std::filesystem::file_size(dir / "checkpoint.bin"), 28 + expected.bytes().size() + 8);
  // One not committed leaves nothing, and the checkpoint before it stands.
  {
    io::CheckpointWriter file(dir / "checkpoint.bin", 1234);
    file.payload().put(std::string("a run that failed while it wrote its checkpoint"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "checkpoint.bin.tmp"));
  EXPECT_EQ(io::read_checkpoint(dir / "checkpoint.bin", 1234), expected.bytes());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace granite
