// The Verlet list: periodic images as 10-bit fields of the 12-byte key, against a brute-force
// search over images; a pair beyond the key's range stops the run with a diagnosis.
#include <gtest/gtest.h>

#include <random>

#include "granite/engine/fault.hpp"
#include "granite/engine/neighbors.hpp"

using namespace granite;
using namespace granite::engine;

namespace {

boundary::PeriodicCell cube(double edge) {
  boundary::PeriodicCell c;
  c.edges = c.reference = Mat3::diagonal(edge, edge, edge);
  return c;
}

}  // namespace

TEST(Neighbors, PeriodicImagesMatchABruteForceSearch) {
  // Unwrapped positions spread over several cells either way (as after a long run): the images
  // reach +-3 and the list must equal the search over every image.
  const double edge = 1e-3, radius = 1e-4, skin = 2e-5;
  const boundary::PeriodicCell cell = cube(edge);
  ParticleStore ps;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-3.0 * edge, 4.0 * edge);
  for (int p = 0; p < 120; ++p) ps.add({u(rng), u(rng), u(rng)}, {}, {}, radius, 1.0, 0);
  const std::vector<Pair> pairs = find_pairs(ps, &cell, skin);

  std::vector<Pair> expected;
  for (std::uint32_t i = 0; i < ps.size(); ++i)
    for (std::uint32_t j = i; j < ps.size(); ++j)
      for (int a = -8; a <= 8; ++a)
        for (int b = -8; b <= 8; ++b)
          for (int c = -8; c <= 8; ++c) {
            if (i == j && !(a > 0 || (a == 0 && (b > 0 || (b == 0 && c > 0))))) continue;
            const Vec3 d = ps.body[j].x + cell.edges * Vec3{double(a), double(b), double(c)} - ps.body[i].x;
            if (norm(d) >= 2.0 * radius + skin) continue;
            Pair p;
            p.i = i, p.j = j;
            p.set_image({a, b, c});
            expected.push_back(p);
          }
  std::sort(expected.begin(), expected.end());
  ASSERT_GT(expected.size(), 20u);
  ASSERT_EQ(pairs.size(), expected.size());
  int largest = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    EXPECT_TRUE(same_contact(pairs[k], expected[k])) << k;
    for (const int m : pairs[k].image()) largest = std::max(largest, std::abs(m));
  }
  EXPECT_GE(largest, 3);  // negative and positive images were stored and read back
}

TEST(Neighbors, ImageBeyondTheKeyIsANumericalFault) {
  const double edge = 1e-3, radius = 1e-4;
  const boundary::PeriodicCell cell = cube(edge);
  ParticleStore ps;
  ps.add({0.5e-3, 0.5e-3, 0.5e-3}, {}, {}, radius, 1.0, 0);
  ps.add({0.5e-3 + Pair::image_limit * edge + 0.15e-3, 0.5e-3, 0.5e-3}, {}, {}, radius, 1.0, 0);
  EXPECT_EQ(find_pairs(ps, &cell, 1e-5).at(0).image()[0], -Pair::image_limit);
  ps.body[1].x.x += edge;  // one cell further: 512 images apart
  try {
    find_pairs(ps, &cell, 1e-5);
    FAIL() << "expected a NumericalFault";
  } catch (const NumericalFault& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("particles 0 and 1"), std::string::npos) << what;
    EXPECT_NE(what.find("(-512, 0, 0)"), std::string::npos) << what;
  }
}
