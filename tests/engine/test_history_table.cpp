// A rebuild's carry of the histories, in place, against a plain map from key to history: random
// old and fresh lists that share part of their pairs, dense and sparse in alternate stretches,
// so that kept rows move up, then down, then up, for a table in columns (a stored spring and
// stiffness) and one as an array of structs.
#include <gtest/gtest.h>

#include <map>
#include <random>
#include <tuple>
#include <type_traits>

#include "granite/engine/history_table.hpp"
#include "granite/engine/neighbors.hpp"

using namespace granite;
using namespace granite::engine;

namespace {

struct ColumnHistory {  // as hertz-mindlin's: kept in columns
  Vec3 spring;
  double stiffness = 0.0;
};
struct RowHistory {  // any other shape: kept as an array of structs
  Vec3 spring;
  double peak = 0.0;
  int branch = 0;
};
static_assert(SpringHistory<ColumnHistory> && !SpringHistory<RowHistory>);

using Key = std::tuple<std::uint32_t, std::uint32_t, std::array<int, 3>>;

Key key_of(const Pair& p) { return {p.i, p.j, p.image()}; }

template <class History>
History random_history(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  History h;
  h.spring = {u(rng), u(rng), u(rng)};
  if constexpr (std::is_same_v<History, ColumnHistory>)
    h.stiffness = u(rng);
  else
    h.peak = u(rng), h.branch = static_cast<int>(rng() % 7);
  return h;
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

template <class History>
void check_carry(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const std::uint32_t rows = 400;
  // The old list is sparse in rows [0, 100), dense in [100, 300) and sparse again after, the
  // fresh one the other way round: kept pairs move up at first, then down, then up again.
  auto middle = [](std::uint32_t i) { return i >= 100 && i < 300; };
  std::vector<Pair> keys = random_list(rng, rows, [&](std::uint32_t i) { return middle(i) ? 0.9 : 0.2; });
  std::vector<Pair> fresh = random_list(rng, rows, [&](std::uint32_t i) { return middle(i) ? 0.2 : 0.9; });
  HistoryTable<History> table;
  table.resize(keys.size());
  struct Old {
    History history;
    bool touching;
    std::size_t row;
  };
  std::map<Key, Old> before;
  for (std::size_t c = 0; c < keys.size(); ++c) {
    const History h = random_history<History>(rng);
    keys[c].touching = rng() % 2;
    table.set(c, h);
    before[key_of(keys[c])] = {h, keys[c].touching != 0, c};
  }
  std::size_t kept = 0, up = 0, down = 0;
  for (std::size_t c = 0; c < fresh.size(); ++c)
    if (const auto was = before.find(key_of(fresh[c])); was != before.end()) ++kept, up += was->second.row < c, down += was->second.row > c;
  ASSERT_GT(up, 50u);
  ASSERT_GT(down, 50u);

  carry_histories(keys, table, std::move(fresh));
  ASSERT_EQ(table.size(), keys.size());
  std::size_t carried = 0;
  for (std::size_t c = 0; c < keys.size(); ++c) {
    const History h = table.get(c);
    const auto was = before.find(key_of(keys[c]));
    if (was == before.end()) {
      EXPECT_EQ(h.spring, Vec3{}) << c;
      EXPECT_EQ(keys[c].touching, 0u) << c;
      continue;
    }
    ++carried;
    const History& expected = was->second.history;
    EXPECT_EQ(h.spring, expected.spring) << c;
    if constexpr (std::is_same_v<History, ColumnHistory>) {
      EXPECT_EQ(h.stiffness, expected.stiffness) << c;
    } else {
      EXPECT_EQ(h.peak, expected.peak) << c;
      EXPECT_EQ(h.branch, expected.branch) << c;
    }
    EXPECT_EQ(keys[c].touching != 0, was->second.touching) << c;
  }
  EXPECT_EQ(carried, kept);
}

}  // namespace

TEST(HistoryTable, RebuildCarriesHistoriesInPlaceInColumns) {
  for (std::uint64_t seed : {1, 2, 3}) check_carry<ColumnHistory>(seed);
}

TEST(HistoryTable, RebuildCarriesHistoriesInPlaceAsRows) {
  for (std::uint64_t seed : {4, 5}) check_carry<RowHistory>(seed);
}

TEST(HistoryTable, RebuildToAnEmptyListAndBack) {
  std::mt19937_64 rng(9);
  std::vector<Pair> keys = random_list(rng, 50, [](std::uint32_t) { return 0.5; });
  HistoryTable<ColumnHistory> table;
  table.resize(keys.size());
  for (std::size_t c = 0; c < keys.size(); ++c) table.set(c, random_history<ColumnHistory>(rng));
  carry_histories(keys, table, std::vector<Pair>{});
  EXPECT_EQ(table.size(), 0u);
  std::vector<Pair> fresh = random_list(rng, 50, [](std::uint32_t) { return 0.5; });
  const std::size_t n = fresh.size();
  carry_histories(keys, table, std::move(fresh));
  ASSERT_EQ(table.size(), n);
  for (std::size_t c = 0; c < n; ++c) EXPECT_EQ(table.get(c).spring, Vec3{});  // rows of a shrunk table come back empty
}
