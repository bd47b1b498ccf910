// The cut of the engine's blocks among the ranks of an MPI run (engine/distribution.hpp): runs of
// consecutive blocks sharing the cost evenly, and the imbalance a rebalance watches. The runs'
// bits are tested against one process in tests/mpi/test_ranks.py.
#include <gtest/gtest.h>

#include <vector>

#include "granite/engine/distribution.hpp"

using granite::engine::cut_blocks;
using granite::engine::cut_imbalance;

TEST(RankCut, EqualBlocksShareEvenly) {
  const std::vector<double> cost(64, 1.0);
  EXPECT_EQ(cut_blocks(cost, 1), (std::vector<std::size_t>{0, 64}));
  EXPECT_EQ(cut_blocks(cost, 2), (std::vector<std::size_t>{0, 32, 64}));
  EXPECT_EQ(cut_blocks(cost, 4), (std::vector<std::size_t>{0, 16, 32, 48, 64}));
  EXPECT_DOUBLE_EQ(cut_imbalance(cost, cut_blocks(cost, 4)), 1.0);
  // 64 blocks on 3 ranks: 21, 22, 21 (each block goes to the rank where its middle falls).
  const std::vector<std::size_t> three = cut_blocks(cost, 3);
  EXPECT_EQ(three, (std::vector<std::size_t>{0, 21, 43, 64}));
  EXPECT_DOUBLE_EQ(cut_imbalance(cost, three), 22.0 * 3.0 / 64.0);
}

TEST(RankCut, CostlyBlocksGetRanksOfTheirOwn) {
  // Half the cost in the first two blocks of eight: two ranks split there.
  const std::vector<double> cost{3, 3, 1, 1, 1, 1, 1, 1};
  EXPECT_EQ(cut_blocks(cost, 2), (std::vector<std::size_t>{0, 2, 8}));
  EXPECT_DOUBLE_EQ(cut_imbalance(cost, {0, 2, 8}), 1.0);
  // Cut by count instead, the first rank carries 8 of 12: 4/3 of the mean, past the threshold.
  EXPECT_DOUBLE_EQ(cut_imbalance(cost, {0, 4, 8}), 8.0 * 2.0 / 12.0);
  EXPECT_GT(cut_imbalance(cost, {0, 4, 8}), granite::engine::rebalance_threshold);
}

TEST(RankCut, MoreRanksThanBlocksLeavesSomeIdle) {
  const std::vector<double> cost(2, 1.0);
  const std::vector<std::size_t> cut = cut_blocks(cost, 4);
  ASSERT_EQ(cut.size(), 5u);
  EXPECT_EQ(cut.front(), 0u);
  EXPECT_EQ(cut.back(), 2u);
  for (std::size_t r = 0; r + 1 < cut.size(); ++r) EXPECT_LE(cut[r], cut[r + 1]);
  EXPECT_DOUBLE_EQ(cut_imbalance(cost, cut), 2.0);  // a rank with one block, against a mean of half
}
