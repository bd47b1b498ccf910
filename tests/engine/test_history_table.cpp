// A rebuild's carry of the histories, in place, against a plain map from key to history: random
// old and fresh lists that share part of their pairs, dense and sparse in alternate stretches,
// so that kept rows move up, then down, then up, for tables in columns (hertz-mindlin's spring and
// stiffness; mindlin-deresiewicz's, with its turning points) and one as an array of structs
// (mindlin-mdr's springs);
// the checkpoint of a history, which refuses one of another law or other fields; and the contact
// table, which keeps keys and histories together.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>
#include <numeric>
#include <random>
#include <tuple>
#include <type_traits>

#include "granite/contact/laws.hpp"
#include "granite/engine/contact_table.hpp"
#include "granite/engine/history_table.hpp"
#include "granite/engine/neighbors.hpp"

using namespace granite;
using namespace granite::engine;

namespace {

using ColumnLaw = contact::HertzMindlinLaw;
using MemoryLaw = contact::MindlinDeresiewiczLaw;  // in columns too, its turning points among them
using RowLaw = contact::MindlinMdrLaw;
static_assert(VectorisableLaw<ColumnLaw> && VectorisableLaw<MemoryLaw> && LaneFlaggingLaw<MemoryLaw> && !VectorisableLaw<RowLaw>);
static_assert(HistoryColumns<MemoryLaw>::count == 3 + 3 + 3 + contact::TurningPoints::depth + 2);

using Key = std::tuple<std::uint32_t, std::uint32_t, std::array<int, 3>>;

Key key_of(const Pair& p) { return {p.i, p.j, p.image()}; }

// Every declared field random.
template <class Law>
typename Law::History random_history(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  typename Law::History h{};
  contact::for_each_history_field<Law>([&](const auto& d) {
    auto& f = h.*d.member;
    using T = std::decay_t<decltype(f)>;
    if constexpr (std::is_same_v<T, Vec3>) {
      f = {u(rng), u(rng), u(rng)};
    } else if constexpr (std::is_same_v<T, double>) {
      f = u(rng);
    } else if constexpr (std::is_same_v<T, std::array<double, std::tuple_size_v<T>>>) {
      for (double& x : f) x = u(rng);
    } else {
      static_assert(std::is_same_v<T, std::array<Vec3, std::tuple_size_v<T>>>);
      for (Vec3& v : f) v = {u(rng), u(rng), u(rng)};
    }
  });
  return h;
}
// Field by field, as declared.
template <class Law>
bool same_history(const typename Law::History& a, const typename Law::History& b) {
  bool same = true;
  contact::for_each_history_field<Law>([&](const auto& d) { same = same && a.*d.member == b.*d.member; });
  return same;
}

// Pairs (i, j, image) with i in [0, rows): each candidate kept with probability `keep(i)`.
template <class Keep>
std::vector<Pair> random_list(std::mt19937_64& rng, std::uint32_t rows, Keep keep) {
  std::vector<Pair> list;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::uint32_t i = 0; i < rows; ++i)
    for (std::uint32_t j = i; j < i + 6; ++j)
      for (int image = -1; image <= 1; ++image) {
        if (j == i && image <= 0) continue;
        if (u(rng) >= keep(i)) continue;
        Pair p;
        p.i = i, p.j = j;
        p.set_image({image, 0, 0});
        list.push_back(p);
      }
  return list;  // in key order by construction
}

template <class Law>
void check_carry(std::uint64_t seed) {
  using History = typename Law::History;
  std::mt19937_64 rng(seed);
  const std::uint32_t rows = 400;
  // The old list is sparse in rows [0, 100), dense in [100, 300) and sparse again after, the
  // fresh one the other way round: kept pairs move up at first, then down, then up again.
  auto middle = [](std::uint32_t i) { return i >= 100 && i < 300; };
  ContactTable<Pair> list(std::make_unique<LawHistories<Law>>());
  std::vector<Pair>& keys = list.keys();
  keys = random_list(rng, rows, [&](std::uint32_t i) { return middle(i) ? 0.9 : 0.2; });
  std::vector<Pair> fresh = random_list(rng, rows, [&](std::uint32_t i) { return middle(i) ? 0.2 : 0.9; });
  HistoryTable<Law>& table = list.histories_of<Law>();
  table.resize(keys.size());
  struct Old {
    History history;
    bool touching;
    std::size_t row;
  };
  std::map<Key, Old> before;
  for (std::size_t c = 0; c < keys.size(); ++c) {
    const History h = random_history<Law>(rng);
    keys[c].touching = rng() % 2;
    table.set(c, h);
    before[key_of(keys[c])] = {h, keys[c].touching != 0, c};
  }
  std::size_t kept = 0, up = 0, down = 0;
  for (std::size_t c = 0; c < fresh.size(); ++c)
    if (const auto was = before.find(key_of(fresh[c])); was != before.end()) ++kept, up += was->second.row < c, down += was->second.row > c;
  ASSERT_GT(up, 50u);
  ASSERT_GT(down, 50u);

  list.replace(std::move(fresh));
  ASSERT_EQ(table.size(), keys.size());
  std::size_t carried = 0;
  for (std::size_t c = 0; c < keys.size(); ++c) {
    const History h = table.get(c);
    const auto was = before.find(key_of(keys[c]));
    if (was == before.end()) {
      EXPECT_TRUE(same_history<Law>(h, History{})) << c;
      EXPECT_EQ(keys[c].touching, 0u) << c;
      continue;
    }
    ++carried;
    const History& expected = was->second.history;
    EXPECT_TRUE(same_history<Law>(h, expected)) << c;
    EXPECT_EQ(keys[c].touching != 0, was->second.touching) << c;
  }
  EXPECT_EQ(carried, kept);
}

struct ChangedLaw {
  static constexpr const char* name = "mindlin-deresiewicz";
  using History = contact::ProjectedSpring;
  static constexpr auto history_schema() {
    return std::tuple{contact::history_field("spring", &History::spring, contact::HistoryTransform::tangent_vector, "")};
  }
};

}  // namespace

TEST(HistoryTable, RebuildCarriesHistoriesInPlaceInColumns) {
  for (std::uint64_t seed : {1, 2, 3}) check_carry<ColumnLaw>(seed);
}

TEST(HistoryTable, RebuildCarriesHistoriesWithTurningPointsInPlaceInColumns) {
  for (std::uint64_t seed : {6, 7}) check_carry<MemoryLaw>(seed);
}

TEST(HistoryTable, RebuildCarriesHistoriesInPlaceAsRows) {
  for (std::uint64_t seed : {4, 5}) check_carry<RowLaw>(seed);
}

TEST(HistoryTable, RebuildToAnEmptyListAndBack) {
  std::mt19937_64 rng(9);
  ContactTable<Pair> list(std::make_unique<LawHistories<ColumnLaw>>());
  list.keys() = random_list(rng, 50, [](std::uint32_t) { return 0.5; });
  HistoryTable<ColumnLaw>& table = list.histories_of<ColumnLaw>();
  table.resize(list.size());
  for (std::size_t c = 0; c < list.size(); ++c) table.set(c, random_history<ColumnLaw>(rng));
  list.replace(std::vector<Pair>{});
  EXPECT_EQ(table.size(), 0u);
  std::vector<Pair> fresh = random_list(rng, 50, [](std::uint32_t) { return 0.5; });
  const std::size_t n = fresh.size();
  list.replace(std::move(fresh));
  ASSERT_EQ(table.size(), n);
  for (std::size_t c = 0; c < n; ++c) EXPECT_EQ(table.get(c).spring, Vec3{});  // rows of a shrunk table come back empty
}

// A checkpoint's histories come back field by field; another law's, or rows with other fields
// (a Granite whose law changed its history), are refused with both lists of fields.
TEST(HistoryTable, CheckpointKeepsEveryFieldAndRefusesAnotherLayout) {
  std::mt19937_64 rng(12);
  std::vector<MemoryLaw::History> rows;
  for (int k = 0; k < 20; ++k) rows.push_back(random_history<MemoryLaw>(rng));
  BinaryWriter out;
  save_histories<MemoryLaw>(out, rows);
  BinaryReader in(out.bytes());
  const auto back = load_histories<MemoryLaw>(in);
  ASSERT_EQ(back.size(), rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) EXPECT_TRUE(same_history<MemoryLaw>(back[k], rows[k])) << k;
  EXPECT_TRUE(in.done());

  BinaryReader other(out.bytes());
  try {
    load_histories<contact::MindlinLaw>(other);
    FAIL() << "another law's histories were read";
  } catch (const CheckpointError& e) {
    EXPECT_STREQ(e.what(), "the checkpoint's contacts follow the mindlin-deresiewicz law; this case uses mindlin");
  }
  // The same law name with fewer fields (ChangedLaw): what a changed history looks like to this Granite.
  BinaryWriter changed;
  save_histories<ChangedLaw>(changed, std::vector<contact::ProjectedSpring>(3));
  BinaryReader from_changed(changed.bytes());
  try {
    load_histories<MemoryLaw>(from_changed);
    FAIL() << "histories with other fields were read";
  } catch (const CheckpointError& e) {
    EXPECT_THAT(std::string(e.what()), ::testing::StartsWith("the checkpoint's mindlin-deresiewicz contact histories hold spring "
                                                             "(24 bytes); this Granite's hold spring (24 bytes), axis (24 bytes)"));
  }
}

// A contact table keeps each key with its history through a reorder (the inner list's
// active-first order, a re-sort) and through a checkpoint, which holds the touching contacts'
// histories alone and gives the others none.
template <class Law>
void check_table_reorder_and_checkpoint(std::uint64_t seed) {
  using History = typename Law::History;
  std::mt19937_64 rng(seed);
  ContactTable<Pair> list(std::make_unique<LawHistories<Law>>());
  list.keys() = random_list(rng, 200, [](std::uint32_t) { return 0.5; });
  HistoryTable<Law>& table = list.histories_of<Law>();
  table.resize(list.size());
  std::map<Key, History> by_key;
  for (std::size_t c = 0; c < list.size(); ++c) {
    list[c].touching = rng() % 3 != 0;
    const History h = list[c].touching ? random_history<Law>(rng) : History{};
    table.set(c, h);
    by_key[key_of(list[c])] = h;
  }
  std::vector<std::uint32_t> from(list.size());
  std::iota(from.begin(), from.end(), 0u);
  std::shuffle(from.begin(), from.end(), rng);
  const std::vector<std::uint32_t> shuffled = from;
  const std::vector<Pair> before = list.keys();
  list.permute(from);
  for (std::size_t c = 0; c < list.size(); ++c) {
    EXPECT_TRUE(same_contact(list[c], before[shuffled[c]])) << c;
    EXPECT_TRUE(same_history<Law>(table.get(c), by_key.at(key_of(list[c])))) << c;
  }

  BinaryWriter out;
  list.save(out);
  ContactTable<Pair> back(std::make_unique<LawHistories<Law>>());
  BinaryReader in(out.bytes());
  back.load(in, [](const Pair&) { return true; });
  EXPECT_TRUE(in.done());
  ASSERT_EQ(back.size(), list.size());
  for (std::size_t c = 0; c < back.size(); ++c) {
    if (c > 0) {
      EXPECT_TRUE(back[c - 1] < back[c]) << "a checkpoint's list is in key order";
    }
    EXPECT_TRUE(same_history<Law>(back.histories_of<Law>().get(c), by_key.at(key_of(back[c])))) << c;
  }
  list.sort_by_key();
  for (std::size_t c = 0; c < list.size(); ++c) EXPECT_TRUE(same_contact(list[c], back[c]) && list[c].touching == back[c].touching) << c;
}

TEST(ContactTable, KeepsKeysWithTheirHistoriesThroughReordersAndCheckpoints) {
  check_table_reorder_and_checkpoint<ColumnLaw>(21);
  check_table_reorder_and_checkpoint<MemoryLaw>(22);
  check_table_reorder_and_checkpoint<RowLaw>(23);
}

namespace {

// A list split into the ranks' parts (keep) and made whole again from the parts' keys and packed
// histories (assign), as an MPI run's ranks do (engine/distribution.cpp): every key and history,
// the law's and the resistance's, comes back in its row.
template <class Law>
void check_split_and_reassembly(std::uint64_t seed) {
  using History = typename Law::History;
  using Resistance = contact::ResistanceHistories;
  std::mt19937_64 rng(seed);
  auto make = [] {
    return ContactTable<Pair>(std::make_unique<LawHistories<Law>>(), std::make_unique<LawHistories<Resistance>>());
  };
  ContactTable<Pair> whole = make();
  whole.keys() = random_list(rng, 300, [](std::uint32_t) { return 0.5; });
  const std::size_t n = whole.size();
  whole.histories_of<Law>().resize(n);
  whole.resistance_histories()->resize(n);
  std::vector<History> laws;
  std::vector<Resistance::History> resistances;
  for (std::size_t c = 0; c < n; ++c) {
    laws.push_back(random_history<Law>(rng)), resistances.push_back(random_history<Resistance>(rng));
    whole.histories_of<Law>().set(c, laws.back()), whole.resistance_histories()->set(c, resistances.back());
    whole.keys()[c].touching = rng() % 2;
  }
  const std::vector<std::size_t> cuts{0, n / 5, n / 5, n / 2, n};  // four parts, one of them empty
  std::vector<Pair> keys;
  std::string histories;
  std::vector<std::uint64_t> sizes;
  for (std::size_t part = 0; part + 1 < cuts.size(); ++part) {
    ContactTable<Pair> mine = make();
    mine.keys() = whole.keys();
    mine.histories_of<Law>() = whole.histories_of<Law>();
    *mine.resistance_histories() = *whole.resistance_histories();
    mine.keep(cuts[part], cuts[part + 1]);
    ASSERT_EQ(mine.size(), cuts[part + 1] - cuts[part]);
    ASSERT_EQ(mine.histories_of<Law>().size(), mine.size());
    for (std::size_t c = 0; c < mine.size(); ++c) {
      EXPECT_EQ(key_of(mine[c]), key_of(whole[cuts[part] + c]));
      EXPECT_TRUE(same_history<Law>(mine.histories_of<Law>().get(c), laws[cuts[part] + c])) << part << " " << c;
      EXPECT_TRUE(same_history<Resistance>(mine.resistance_histories()->get(c), resistances[cuts[part] + c])) << part << " " << c;
    }
    keys.insert(keys.end(), mine.keys().begin(), mine.keys().end());
    histories += mine.pack_histories(0, mine.size());
    sizes.push_back(mine.size());
  }
  ContactTable<Pair> back = make();
  back.assign(std::move(keys), histories, sizes);
  ASSERT_EQ(back.size(), n);
  ASSERT_EQ(back.histories_of<Law>().size(), n);
  ASSERT_EQ(back.resistance_histories()->size(), n);
  for (std::size_t c = 0; c < n; ++c) {
    EXPECT_EQ(key_of(back[c]), key_of(whole[c]));
    EXPECT_EQ(back[c].touching, whole[c].touching);
    EXPECT_TRUE(same_history<Law>(back.histories_of<Law>().get(c), laws[c])) << c;
    EXPECT_TRUE(same_history<Resistance>(back.resistance_histories()->get(c), resistances[c])) << c;
  }
}

}  // namespace

TEST(ContactTable, SplitIntoPartsAndMadeWholeKeepsEveryHistory) {
  check_split_and_reassembly<ColumnLaw>(31);
  check_split_and_reassembly<MemoryLaw>(32);
  check_split_and_reassembly<RowLaw>(33);
}
