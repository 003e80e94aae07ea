#pragma once
/// Branch-free elementary functions that the compiler can vectorize (std::log is a call into
/// libm, which stops vectorization of the contact loop). Written with + - * / only, in a fixed
/// order, so a vectorized and a scalar build give bitwise the same values (no FMA contraction:
/// the vector kernels are built with -ffp-contract=off).
#include <bit>
#include <cstdint>

namespace gleb::dem {

/// Natural logarithm of a positive, normal, finite x (no checks: the callers guarantee it).
/// The classical reduction x = 2^k (1 + f), sqrt(2)/2 <= 1 + f < sqrt(2), s = f / (2 + f),
/// log(1 + f) = 2 atanh(s), with the minimax polynomial of Sun's fdlibm (error below 1 ulp;
/// tests/unit/contact_test.cpp checks it against std::log over the range the contact laws use).
inline double LogPos(double x) {
  constexpr uint64_t kMant = (uint64_t{1} << 52) - 1;
  constexpr uint64_t kOne = uint64_t{1023} << 52;
  const uint64_t u = std::bit_cast<uint64_t>(x);
  const uint64_t eb = u >> 52;  // biased exponent (x > 0: no sign bit)
  const double m1 = std::bit_cast<double>((u & kMant) | kOne);  // [1, 2)
  const bool big = m1 > 1.4142135623730951;
  const double m = big ? 0.5 * m1 : m1;  // [sqrt(2)/2, sqrt(2))
  // Exponent as a double without an int64 -> double conversion (no AVX2 instruction for it):
  // 2^52 + eb is exactly representable, its bits are 0x4330... | eb.
  const double kd = std::bit_cast<double>(eb | (uint64_t{0x433} << 52)) -
                    (4503599627370496.0 + 1023.0) + (big ? 1.0 : 0.0);
  const double f = m - 1.0;
  const double s = f / (2.0 + f);
  const double z = s * s, w = z * z;
  const double t1 = w * (3.999999999940941908e-01 +
                         w * (2.222219843214978396e-01 + w * 1.531383769920937332e-01));
  const double t2 = z * (6.666666666666735130e-01 +
                         w * (2.857142874366239149e-01 +
                              w * (1.818357216161805012e-01 + w * 1.479819860511658591e-01)));
  const double R = t2 + t1;
  const double hfsq = 0.5 * f * f;
  constexpr double kLn2Hi = 6.93147180369123816490e-01, kLn2Lo = 1.90821492927058770002e-10;
  return kd * kLn2Hi - ((hfsq - (s * (hfsq + R) + kd * kLn2Lo)) - f);
}

}  // namespace gleb::dem
