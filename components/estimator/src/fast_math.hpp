// Branch-free float exp and log that the compiler can vectorise (no errno, no calls). Errors are
// around 1e-6, far below what a log-weight needs. Internal to the estimator library.
#pragma once

#include <cstdint>
#include <cstring>

namespace ipt::estimator::detail {

inline float bits_to_float(std::int32_t bits) {
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}
inline std::int32_t float_to_bits(float f) {
  std::int32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  return bits;
}

// Branch-free select: GCC will not if-convert a float ?: in a loop without -ffinite-math-only,
// which would keep the loop scalar. Integer masks vectorise.
inline float select(bool take_a, float a, float b) {
  const std::int32_t mask = -static_cast<std::int32_t>(take_a);
  return bits_to_float((float_to_bits(a) & mask) | (float_to_bits(b) & ~mask));
}

// exp(x) for x <= 88; exactly 0 below x = -80 (a weight under 1e-35 of the best is nothing, and
// results near FLT_MIN would be denormals, which cost a microcode assist each).
inline float fast_exp(float x) {
  const bool keep = x > -80.0f;
  x = select(keep, x, -80.0f);
  x = select(x < 88.0f, x, 88.0f);
  constexpr float kLog2e = 1.44269504088896341f;
  constexpr float kRound = 12582912.0f;  // 1.5 * 2^23: adding it rounds to nearest integer
  const float n = (x * kLog2e + kRound) - kRound;
  const float r = x - n * 0.693359375f + n * 2.12194440e-4f;
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * r * r + r + 1.0f;
  const auto e = static_cast<std::int32_t>(n);
  return select(keep, p * bits_to_float((e + 127) << 23), 0.0f);
}

// log(x) for positive normal x: x = 2^e m, m in [1, 2), log m = 2 atanh(s), s = (m-1)/(m+1)
// in [0, 1/3], by its odd series to s^11 (absolute error < 1e-6). No branch, so it vectorises.
inline float fast_log(float x) {
  const std::int32_t bits = float_to_bits(x);
  const float e = static_cast<float>(((bits >> 23) & 0xff) - 127);
  const float m = bits_to_float((bits & 0x007fffff) | 0x3f800000);
  const float s = (m - 1.0f) / (m + 1.0f);
  const float s2 = s * s;
  float p = 1.0f / 11.0f;
  p = p * s2 + 1.0f / 9.0f;
  p = p * s2 + 1.0f / 7.0f;
  p = p * s2 + 1.0f / 5.0f;
  p = p * s2 + 1.0f / 3.0f;
  p = p * s2 + 1.0f;
  return 2.0f * s * p + 0.69314718055994531f * e;
}

}  // namespace ipt::estimator::detail
