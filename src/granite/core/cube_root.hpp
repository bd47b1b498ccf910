#pragma once
// A cube root that GCC vectorises, for the Mindlin-Deresiewicz curves (contact/masing.hpp),
// which the contact pass evaluates in vector lanes and, for the lanes it cannot finish, in scalar
// code: both must give the same bits. std::cbrt is a libm call the vectoriser leaves alone, and
// glibc's vector cbrt (libmvec, only with -ffast-math) is another algorithm than its scalar one,
// so it would make a lane's result depend on the path it took; no Debian library offers one
// inline function for both. Hence this one, written once and inlined in both paths.
//
// Method: x = m 2^e with m in [1, 2); e = 3q + r splits into 2^q exactly and m 2^r in [1, 8). A
// degree-4 polynomial (Chebyshev fit on [1, 2), relative error 1.2e-5) times 2^(r/3) gives y0,
// cut to 17 significant bits so that y0^3 is exact in double precision; then the root is
// y0 (1 + rho)^(1/3), rho = (m 2^r - y0^3) / y0^3 (|rho| < 1e-4, the difference exact), by the
// series 1 + rho/3 - rho^2/9 + 5 rho^3/81 (its remainder below 2e-18). The only rounding of
// weight is the last addition: the error stays within 0.51 ulp (tests/core/test_cube_root.cpp
// measures it against long-double and std::cbrt over the whole range). Integer work is shifts and
// masks on the bits, so it vectorises on any x86-64 vector unit; no branch: selects.
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace granite {

[[gnu::always_inline]] inline double cube_root(double x) {
  const double ax = std::abs(x);
  const bool subnormal = ax < 0x1p-1022;  // scaled up by 2^54 first, the root down by 2^-18
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(subnormal ? ax * 0x1p54 : ax);
  const double m = std::bit_cast<double>((bits & 0x000fffffffffffffull) | 0x3ff0000000000000ull);
  const double e = std::bit_cast<double>((bits >> 52) | 0x4330000000000000ull) - 0x1p52;  // biased exponent
  // floor(e / 3) = round((e - 1) / 3), rounded by adding 2^52: the integer in its low bits.
  const double third = (e - 1.0) * (1.0 / 3.0) + 0x1p52;
  const double r = e - 3.0 * (third - 0x1p52);
  const bool r1 = (r > 0.5) & (r < 1.5), r2 = r > 1.5;
  const double reduced = m * (r2 ? 4.0 : r1 ? 2.0 : 1.0);  // m 2^r, exact
  const double t = 2.0 * m - 3.0;
  const double p =
      0x1.250be7f34a98cp+0 +
      t * (0x1.0462a47a5ce55p-3 + t * (-0x1.ce51b43b8a6f7p-7 + t * (0x1.702d552df4e71p-9 + t * -0x1.50ad875e131ecp-11)));
  const double scaled = p * (r2 ? 0x1.965fea53d6e3cp+0 : r1 ? 0x1.428a2f98d728bp+0 : 1.0);  // 2^(r/3)
  const double y0 = std::bit_cast<double>(std::bit_cast<std::uint64_t>(scaled) & 0xfffffff000000000ull);
  const double cube = y0 * y0 * y0;
  const double rho = (reduced - cube) / cube;
  const double y = y0 + y0 * (rho * (1.0 / 3.0 - rho * (1.0 / 9.0 - rho * (5.0 / 81.0))));
  // 2^(q - 341): the biased exponent e = 3q + r of x becomes q + 682 in the root.
  const std::uint64_t q = std::bit_cast<std::uint64_t>(third) & 0xfffull;
  const double power = std::bit_cast<double>((q + 682) << 52) * (subnormal ? 0x1p-18 : 1.0);
  const bool regular = (ax > 0.0) & (ax <= std::numeric_limits<double>::max());  // not 0, inf or NaN: x itself
  return regular ? std::copysign(y * power, x) : x;
}

}  // namespace granite
