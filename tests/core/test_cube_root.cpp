// cube_root (core/cube_root.hpp) over the whole range of doubles: its error against a long-double
// reference, its distance from std::cbrt, exact cubes, and the special values.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <random>

#include "granite/core/cube_root.hpp"

using granite::cube_root;

namespace {

// Distance in ulps between two finite doubles of the same sign.
std::uint64_t ulps_apart(double a, double b) {
  const auto x = std::bit_cast<std::uint64_t>(a), y = std::bit_cast<std::uint64_t>(b);
  return x > y ? x - y : y - x;
}
// |y - cbrt(x)| in units of y's last place, cbrt(x) from long double (64-bit significand).
double ulp_error(double x, double y) {
  const long double exact = std::cbrt(static_cast<long double>(x));
  const long double ulp = std::nextafter(std::abs(y), std::numeric_limits<double>::infinity()) - std::abs(y);
  return static_cast<double>(std::abs(static_cast<long double>(y) - exact) / ulp);
}

}  // namespace

TEST(CubeRoot, WithinHalfAnUlpOverEveryExponent) {
  std::mt19937_64 rng(20261215);
  double worst = 0.0, worst_libm = 0.0;
  std::uint64_t worst_from_libm = 0;
  for (int k = 0; k < 2'000'000; ++k) {
    // Uniform bit patterns: every exponent equally often, subnormals and negatives included.
    const double x = std::bit_cast<double>(rng());
    if (!std::isfinite(x) || x == 0.0) continue;
    const double y = cube_root(x);
    worst = std::max(worst, ulp_error(x, y));
    worst_from_libm = std::max(worst_from_libm, ulps_apart(y, std::cbrt(x)));
    worst_libm = std::max(worst_libm, ulp_error(x, std::cbrt(x)));
  }
  std::cout << "cube_root: worst error " << worst << " ulp; std::cbrt (glibc): " << worst_libm << " ulp; at most "
            << worst_from_libm << " ulp apart\n";
  EXPECT_LT(worst, 0.51);  // nearly correctly rounded, and closer than glibc's cbrt
  EXPECT_LT(worst, worst_libm);
  EXPECT_LE(worst_from_libm, 4u);
}

TEST(CubeRoot, TheUnitIntervalTheContactLawsUse) {
  // u^(2/3) = cube_root(u^2) and (1 - |xi|)^(1/3) for u, |xi| in [0, 1] (masing.hpp).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double worst = 0.0;
  for (int k = 0; k < 1'000'000; ++k) {
    const double x = u(rng);
    worst = std::max({worst, ulp_error(x, cube_root(x)), ulp_error(x * x, cube_root(x * x))});
  }
  EXPECT_LT(worst, 0.51);
}

TEST(CubeRoot, ExactCubesAndSpecialValues) {
  for (std::int64_t n = 1; n <= 1 << 17; ++n) {
    const double c = static_cast<double>(n * n * n);
    ASSERT_EQ(cube_root(c), static_cast<double>(n)) << n;
    ASSERT_EQ(cube_root(-c), -static_cast<double>(n)) << n;
  }
  EXPECT_EQ(cube_root(0.125), 0.5);
  EXPECT_EQ(std::bit_cast<std::uint64_t>(cube_root(0.0)), std::bit_cast<std::uint64_t>(0.0));
  EXPECT_EQ(std::bit_cast<std::uint64_t>(cube_root(-0.0)), std::bit_cast<std::uint64_t>(-0.0));
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(cube_root(inf), inf);
  EXPECT_EQ(cube_root(-inf), -inf);
  EXPECT_TRUE(std::isnan(cube_root(std::numeric_limits<double>::quiet_NaN())));
  for (double x : {std::numeric_limits<double>::denorm_min(), std::numeric_limits<double>::min(),
                   std::numeric_limits<double>::max(), 0x1p-1030, 3e-310}) {
    EXPECT_LT(ulp_error(x, cube_root(x)), 0.51) << x;
    EXPECT_EQ(cube_root(-x), -cube_root(x)) << x;
  }
}
