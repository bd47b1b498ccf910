// The shares of the whole state among the ranks of an MPI run (distribution.hpp says when a step
// needs one), and a checkpoint's contacts, which come to rank 0 section by section in pieces.
#include <algorithm>
#include <cstdlib>
#include <string>
#include <utility>

#include "granite/core/binary.hpp"
#include "granite/engine/distribution.hpp"
#include "granite/engine/engine.hpp"
#include "granite/parallel/ranks.hpp"

namespace granite::engine {

namespace {

// A checkpoint's contacts come to rank 0 in pieces of at most this many bytes (save_on_root):
// what a rank holds of them beyond its table, in a message of a size any MPI library sends well.
// GRANITE_TEST_SAVE_PIECE=BYTES asks for smaller ones, for the test that many pieces make the
// same file.
std::size_t save_piece_bytes() {
  static const std::size_t bytes = [] {
    const char* asked = std::getenv("GRANITE_TEST_SAVE_PIECE");
    const unsigned long long test = asked ? std::strtoull(asked, nullptr, 10) : 0;
    return test > 0 ? static_cast<std::size_t>(test) : std::size_t{8} << 20;
  }();
  return bytes;
}

}  // namespace

// Every rank's own pairs with their histories, in rank order, into `whole` on every rank (each
// block's pairs still active first, as its ranks held them).
void Engine::gather_own_pairs(ContactTable<Pair>& whole) const {
  parallel::Ranks& group = parallel::ranks();
  const std::size_t first = own_first_pair(), end = own_end_pair();
  const std::vector<Pair>& keys = pairs_.keys();
  const std::vector<std::uint64_t> sizes = group.gather_all(std::vector<std::uint64_t>{end - first});
  std::vector<Pair> all = group.gather_all(
      std::vector<Pair>(keys.begin() + static_cast<std::ptrdiff_t>(first), keys.begin() + static_cast<std::ptrdiff_t>(end)));
  whole.assign(std::move(all), group.gather_all(pairs_.pack_histories(first, end)), sizes);
}

// The whole list on every rank.
void Engine::share_lists() {
  gather_own_pairs(pairs_);
  whole_list_ = true;
  std::size_t c = 0;
  inactive_pairs_ = 0;
  for (Block& block : blocks_) {  // the pairs are grouped by block
    std::size_t active = 0;
    block.first_pair = c;
    for (; c < pairs_.size() && pairs_[c].i < block.end; ++c) active += pairs_[c].active;
    block.end_pair = c, block.end_active = block.first_pair + active;
    inactive_pairs_ += block.end_pair - block.end_active;
  }
}

void Engine::save_on_root(BinaryWriter& out) {
  parallel::Ranks& group = parallel::ranks();
  share(Shared::state);                // the particles' records and the displacements current on every rank
  if (!distributed_ || whole_list_) {  // the same on every rank
    if (group.root()) save(out);
    return;
  }
  // The pairs' sections of save, each from every rank in turn, its rows in key order (the ranks'
  // rows follow each other's in key order): rank 0 writes its own and takes the others' in pieces
  // of at most save_piece_bytes(), so that no rank holds more of the list than a piece beside its
  // table (`out` sends the file's bytes on as they come: io::CheckpointWriter).
  const parallel::Traffic before = group.traffic();
  const ContactTable<Pair>::SaveOrder order = pairs_.save_order(own_first_pair(), own_end_pair());
  const std::vector<std::uint64_t> counts =
      group.gather_to_root(std::vector<std::uint64_t>{order.rows.size(), order.touching.size()});
  std::uint64_t rows = 0, touching = 0;
  for (std::size_t k = 0; k < counts.size(); k += 2) rows += counts[k], touching += counts[k + 1];
  BinaryWriter piece;
  std::string received;
  for (std::size_t s = 0; s < pairs_.saved_sections(); ++s) {
    const std::size_t row = pairs_.saved_row_bytes(s), rows_a_piece = std::max<std::size_t>(1, save_piece_bytes() / row);
    if (!group.root()) {
      for (std::size_t a = 0, n = ContactTable<Pair>::section_rows(order, s); a < n; a += rows_a_piece) {
        piece.clear();
        pairs_.save_section(piece, order, s, a, std::min(n, a + rows_a_piece));
        group.exchange({{0, piece.bytes().data(), piece.bytes().size(), nullptr, 0}});
      }
      continue;
    }
    pairs_.save_header(out, s, rows, touching);
    pairs_.save_section(out, order, s, 0, ContactTable<Pair>::section_rows(order, s));
    for (std::size_t r = 1; r < static_cast<std::size_t>(group.size()); ++r)
      for (std::size_t a = 0, n = counts[2 * r + (s == 0 ? 0 : 1)]; a < n; a += rows_a_piece) {
        received.resize((std::min(n, a + rows_a_piece) - a) * row);
        group.exchange({{static_cast<int>(r), nullptr, 0, received.data(), received.size()}});
        out.append(received);
      }
  }
  share_.whole_share_traffic += group.traffic() - before;
  if (group.root()) save_besides_pairs(out);
}

void Engine::share(Shared level) {
  if (!distributed_ || shared_ >= level) return;
  const parallel::Traffic before = parallel::ranks().traffic();
  ParticleStore& ps = w_.particles;
  if (shared_ < Shared::bodies) share_ranges(ps.body, &Engine::rank_first_particle);
  if (level >= Shared::particles && shared_ < Shared::particles) share_ranges(ps.load, &Engine::rank_first_particle);
  if (level >= Shared::state && shared_ < Shared::state) share_ranges(displacement_, &Engine::rank_first_particle);
  if (level == Shared::all) share_lists();
  shared_ = level;
  ++share_.whole_shares;
  share_.whole_share_traffic += parallel::ranks().traffic() - before;
}

}  // namespace granite::engine
