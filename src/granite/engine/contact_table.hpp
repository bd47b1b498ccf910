#pragma once
// A contact list: each listed contact's key (its particles, or a particle and a wall, and the
// flags the engine keeps with it) and its history, kept in step through every reorder. The keys
// are the same for every law; the histories are the law's (history_table.hpp), and, in a run with
// rolling or twisting resistance, the resistance's beside them (contact/rolling_resistance.hpp),
// behind HistoryStore, so the engine's list operations (rebuild, inner-list update, re-sort,
// checkpoint) are written once for every law, with one virtual call per operation, not per
// contact. The contact pass reads and writes the histories typed, through histories_of<Law>.
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <numeric>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "granite/contact/rolling_resistance.hpp"
#include "granite/core/binary.hpp"
#include "granite/core/permute.hpp"
#include "granite/engine/history_table.hpp"
#include "granite/engine/neighbors.hpp"

namespace granite::engine {

// A particle listed against a wall.
struct WallPair {
  std::uint32_t particle, wall;
  std::uint8_t touching = 0;  // in contact at the last force evaluation (not part of the key)
  // The struct's padding, named and zeroed: checkpoints write the list as bytes, and padding left
  // to chance made two saves of the same state differ.
  std::uint8_t unused[3] = {};
  friend bool operator<(const WallPair& a, const WallPair& b) { return a.particle != b.particle ? a.particle < b.particle : a.wall < b.wall; }
  friend bool same_contact(const WallPair& a, const WallPair& b) { return a.particle == b.particle && a.wall == b.wall; }
};

static_assert(sizeof(WallPair) == 12 && std::has_unique_object_representations_v<WallPair>);

inline constexpr std::uint32_t unmatched_contact = UINT32_MAX;

// For a rebuild from the sorted list `keys` to the sorted list `fresh`: match[c] is the row of
// fresh[c] in `keys`, or unmatched_contact for a contact not listed before; a matched fresh key
// takes its touching flag. Both lists are sorted, so the matches increase with c.
template <class Key>
std::vector<std::uint32_t> match_contacts(const std::vector<Key>& keys, std::vector<Key>& fresh) {
  std::vector<std::uint32_t> match(fresh.size(), unmatched_contact);
  for (std::size_t c = 0, old = 0; c < fresh.size(); ++c) {
    while (old < keys.size() && keys[old] < fresh[c]) ++old;
    if (old < keys.size() && same_contact(keys[old], fresh[c]))
      match[c] = static_cast<std::uint32_t>(old), fresh[c].touching = keys[old].touching;
  }
  return match;
}

// Row c of the table receives old row match[c], or no history where it is unmatched, in place:
// the table holds no second copy during a rebuild. Rows moving to a lower index go in increasing
// order, those moving to a higher index in decreasing order: neither overwrites a row that either
// still has to read (a row moving down reads above itself, beyond every row written before it; one
// moving up reads below every row written before it, and below every source of a row moving down).
template <HistoryDescription D>
void carry_rows(HistoryTable<D>& history, const std::vector<std::uint32_t>& match) {
  using History = typename D::History;
  const std::size_t n = match.size();
  if (n > history.size()) history.resize(n);
  for (std::size_t c = 0; c < n; ++c)
    if (match[c] != unmatched_contact && match[c] > c) history.set(c, history.get(match[c]));
  for (std::size_t c = n; c-- > 0;)
    if (match[c] != unmatched_contact && match[c] < c) history.set(c, history.get(match[c]));
  for (std::size_t c = 0; c < n; ++c)
    if (match[c] == unmatched_contact) history.set(c, History{});
  history.resize(n);
}

// What the list operations ask of a table of histories, whatever the law.
class HistoryStore {
 public:
  virtual ~HistoryStore() = default;
  virtual std::size_t size() const = 0;
  virtual void clear(std::size_t row) = 0;  // no history: the contact is open
  // Row c receives row from[c]; `from` is used up (core/permute.hpp).
  virtual void permute(std::vector<std::uint32_t>& from) = 0;
  virtual void carry(const std::vector<std::uint32_t>& match) = 0;  // carry_rows
  // Checkpoints: the header of `rows` histories, and the given rows' histories in that order
  // (save_histories: the header, then the rows); `load` reads them back into a table of `size`
  // rows, every other row without a history.
  virtual void save_header(BinaryWriter& out, std::uint64_t rows) const = 0;
  virtual void save_rows(BinaryWriter& out, std::span<const std::uint32_t> rows) const = 0;
  virtual std::size_t saved_row_bytes() const = 0;  // what save_rows writes of a row
  virtual void load(BinaryReader& in, std::size_t size, const std::vector<std::uint32_t>& rows) = 0;
  // Rows [first, end) as bytes, and bytes back into the rows from `first` on: the ranks of an MPI
  // run share the histories of the contacts each evaluates (engine/distribution.hpp).
  virtual std::size_t row_bytes() const = 0;
  virtual std::string pack(std::size_t first, std::size_t end) const = 0;
  virtual void unpack(std::string_view bytes, std::size_t first) = 0;
  // `rows` rows, the new ones without a history; and rows [first, end) alone, moved to the front,
  // in a table of their size (the memory of the others given back).
  virtual void resize(std::size_t rows) = 0;
  virtual void keep(std::size_t first, std::size_t end) = 0;
};

template <HistoryDescription D>
class LawHistories final : public HistoryStore {
 public:
  using History = typename D::History;
  HistoryTable<D> table;

  std::size_t size() const override { return table.size(); }
  void clear(std::size_t row) override { table.set(row, History{}); }
  void permute(std::vector<std::uint32_t>& from) override {
    permute_by_cycles(
        from, [this](std::size_t c) { return table.get(c); }, [this](std::size_t c, const History& h) { table.set(c, h); });
  }
  void carry(const std::vector<std::uint32_t>& match) override { carry_rows(table, match); }
  void save_header(BinaryWriter& out, std::uint64_t rows) const override { save_history_header<D>(out, rows); }
  void save_rows(BinaryWriter& out, std::span<const std::uint32_t> rows) const override {
    for (const std::uint32_t c : rows) save_history_row<D>(out, table.get(c));
  }
  std::size_t saved_row_bytes() const override {
    std::size_t bytes = 0;
    contact::for_each_history_field<D>([&](const auto& d) { bytes += sizeof(History{}.*d.member); });
    return bytes;
  }
  void load(BinaryReader& in, std::size_t size, const std::vector<std::uint32_t>& rows) override {
    const std::vector<History> kept = load_histories<D>(in);
    if (kept.size() != rows.size()) throw CheckpointError("checkpoint contact tables are corrupt");
    table.resize(size);
    for (std::size_t c = 0; c < size; ++c) table.set(c, History{});
    for (std::size_t k = 0; k < rows.size(); ++k) table.set(rows[k], kept[k]);
  }
  std::size_t row_bytes() const override { return sizeof(History); }
  std::string pack(std::size_t first, std::size_t end) const override {
    static_assert(std::is_trivially_copyable_v<History>);
    std::string out((end - first) * sizeof(History), '\0');
    for (std::size_t c = first; c < end; ++c) {
      const History h = table.get(c);
      std::memcpy(out.data() + (c - first) * sizeof(History), &h, sizeof(History));
    }
    return out;
  }
  void unpack(std::string_view bytes, std::size_t first) override {
    for (std::size_t k = 0; k < bytes.size() / sizeof(History); ++k) {
      History h;
      std::memcpy(&h, bytes.data() + k * sizeof(History), sizeof(History));
      table.set(first + k, h);
    }
  }
  void resize(std::size_t rows) override { table.resize(rows); }
  void keep(std::size_t first, std::size_t end) override {
    HistoryTable<D> kept;
    kept.resize(end - first);
    for (std::size_t c = first; c < end; ++c) kept.set(c - first, table.get(c));
    table = std::move(kept);
  }
};

template <class Key>
class ContactTable {
 public:
  // `resistance`: null in a run without rolling or twisting resistance.
  explicit ContactTable(std::unique_ptr<HistoryStore> histories, std::unique_ptr<HistoryStore> resistance = nullptr)
      : histories_(std::move(histories)), resistance_(std::move(resistance)) {}

  std::size_t size() const { return keys_.size(); }
  std::vector<Key>& keys() { return keys_; }
  const std::vector<Key>& keys() const { return keys_; }
  Key& operator[](std::size_t c) { return keys_[c]; }
  const Key& operator[](std::size_t c) const { return keys_[c]; }
  // Row c without a history (the contact is open).
  void clear_history(std::size_t c) {
    histories_->clear(c);
    if (resistance_) resistance_->clear(c);
  }
  // The histories typed, for the law's contact pass (a table made for another law is a bug).
  template <HistoryDescription D>
  HistoryTable<D>& histories_of() {
    return static_cast<LawHistories<D>&>(*histories_).table;
  }
  template <HistoryDescription D>
  const HistoryTable<D>& histories_of() const {
    return static_cast<const LawHistories<D>&>(*histories_).table;
  }
  using ResistanceTable = HistoryTable<contact::ResistanceHistories>;
  // The resistance's histories; null without resistance.
  ResistanceTable* resistance_histories() {
    return resistance_ ? &static_cast<LawHistories<contact::ResistanceHistories>&>(*resistance_).table : nullptr;
  }
  const ResistanceTable* resistance_histories() const {
    return resistance_ ? &static_cast<const LawHistories<contact::ResistanceHistories>&>(*resistance_).table : nullptr;
  }

  // A rebuild: the sorted fresh list replaces the sorted list; a contact listed before keeps its
  // history and touching flag, a new one starts from none.
  void replace(std::vector<Key>&& fresh) {
    const std::vector<std::uint32_t> match = match_contacts(keys_, fresh);
    std::vector<Key>().swap(keys_);
    keys_ = std::move(fresh);
    histories_->carry(match);
    if (resistance_) resistance_->carry(match);
  }

  // Moves keys and histories together so that row c holds what was at from[c], in place; `from`
  // is used up.
  void permute(std::vector<std::uint32_t>& from) {
    std::vector<std::uint32_t> for_keys = from;
    permute_by_cycles(
        for_keys, [this](std::size_t c) { return keys_[c]; }, [this](std::size_t c, const Key& k) { keys_[c] = k; });
    if (resistance_) {
      std::vector<std::uint32_t> for_resistance = from;
      resistance_->permute(for_resistance);
    }
    histories_->permute(from);
  }
  void sort_by_key() {
    std::vector<std::uint32_t> from = key_order();
    permute(from);
  }

  // Rows [first, end)'s histories (the law's, then the resistance's) as bytes, and back.
  std::string pack_histories(std::size_t first, std::size_t end) const {
    return resistance_ ? histories_->pack(first, end) + resistance_->pack(first, end) : histories_->pack(first, end);
  }
  std::size_t history_row_bytes() const { return histories_->row_bytes() + (resistance_ ? resistance_->row_bytes() : 0); }
  void unpack_histories(std::string_view bytes, std::size_t first, std::size_t end) {
    const std::size_t law_bytes = histories_->row_bytes() * (end - first);
    histories_->unpack(bytes.substr(0, law_bytes), first);
    if (resistance_) resistance_->unpack(bytes.substr(law_bytes), first);
  }

  // Rows [first, end) alone (an MPI rank's own contacts, engine/distribution.hpp), their memory
  // only.
  void keep(std::size_t first, std::size_t end) {
    std::vector<Key>(keys_.begin() + static_cast<std::ptrdiff_t>(first), keys_.begin() + static_cast<std::ptrdiff_t>(end))
        .swap(keys_);
    histories_->keep(first, end);
    if (resistance_) resistance_->keep(first, end);
  }
  // The list made of parts, one after the other (the ranks' own contacts): `keys`, their
  // `histories` as the parts' pack_histories one after the other, and each part's size.
  void assign(std::vector<Key>&& keys, std::string_view histories, const std::vector<std::uint64_t>& part_sizes) {
    std::vector<Key>().swap(keys_);
    keys_ = std::move(keys);
    histories_->resize(keys_.size());
    if (resistance_) resistance_->resize(keys_.size());
    std::size_t first = 0, at = 0;
    for (const std::uint64_t rows : part_sizes) {
      const std::size_t bytes = rows * history_row_bytes();
      unpack_histories(histories.substr(at, bytes), first, first + rows);
      first += rows, at += bytes;
    }
  }

  // In key order (the engine keeps its list in blocks' active-first order): every key, then the
  // touching ones' histories (the law's, then the resistance's).
  void save(BinaryWriter& out) const {
    const SaveOrder order = save_order(0, keys_.size());
    for (std::size_t s = 0; s < saved_sections(); ++s) {
      save_header(out, s, order.rows.size(), order.touching.size());
      save_section(out, order, s, 0, section_rows(order, s));
    }
  }
  // save's sections (the keys, the law's histories, the resistance's where there is resistance),
  // written in parts for a list held in parts: an MPI run's ranks' own rows, every key of a part
  // before every key of the next. A part's rows [first, end) in key order and the touching ones
  // among them; each section's header, given the counts over all the parts; and a range of a
  // part's rows of a section, each saved_row_bytes long.
  struct SaveOrder {
    std::vector<std::uint32_t> rows, touching;
  };
  SaveOrder save_order(std::size_t first, std::size_t end) const {
    SaveOrder order{key_order(first, end), {}};
    for (const std::uint32_t c : order.rows)
      if (keys_[c].touching) order.touching.push_back(c);
    return order;
  }
  std::size_t saved_sections() const { return resistance_ ? 3 : 2; }
  static std::size_t section_rows(const SaveOrder& order, std::size_t section) {
    return section == 0 ? order.rows.size() : order.touching.size();
  }
  std::size_t saved_row_bytes(std::size_t section) const { return section == 0 ? sizeof(Key) : store(section).saved_row_bytes(); }
  void save_header(BinaryWriter& out, std::size_t section, std::uint64_t rows, std::uint64_t touching) const {
    if (section == 0)
      out.put(rows);
    else
      store(section).save_header(out, touching);
  }
  void save_section(BinaryWriter& out, const SaveOrder& order, std::size_t section, std::size_t from, std::size_t to) const {
    if (section > 0) return store(section).save_rows(out, std::span(order.touching).subspan(from, to - from));
    for (std::size_t k = from; k < to; ++k) out.put(keys_[order.rows[k]]);
  }
  // The list as saved (key order), each key checked by `valid`.
  template <class Valid>
  void load(BinaryReader& in, Valid valid) {
    std::vector<Key> saved;
    in.get(saved);
    std::vector<std::uint32_t> touching;
    for (std::size_t c = 0; c < saved.size(); ++c) {
      if (!valid(saved[c]) || (c > 0 && !(saved[c - 1] < saved[c]))) throw CheckpointError("checkpoint contact lists are corrupt");
      if (saved[c].touching) touching.push_back(static_cast<std::uint32_t>(c));
    }
    histories_->load(in, saved.size(), touching);
    if (resistance_) resistance_->load(in, saved.size(), touching);
    std::vector<Key>().swap(keys_);
    keys_ = std::move(saved);
  }

 private:
  std::vector<Key> keys_;
  std::unique_ptr<HistoryStore> histories_, resistance_;

  const HistoryStore& store(std::size_t section) const { return section == 1 ? *histories_ : *resistance_; }
  std::vector<std::uint32_t> key_order(std::size_t first = 0, std::size_t end = SIZE_MAX) const {
    std::vector<std::uint32_t> order(std::min(end, keys_.size()) - first);
    std::iota(order.begin(), order.end(), static_cast<std::uint32_t>(first));
    std::sort(order.begin(), order.end(), [this](std::uint32_t a, std::uint32_t b) { return keys_[a] < keys_[b]; });
    return order;
  }
};

}  // namespace granite::engine
