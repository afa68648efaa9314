#include "core/distance.h"

#include <immintrin.h>

namespace jr {
namespace {

float SquaredL2Scalar(const float* a, const float* b, int n) {
  // Four partial sums so that the compiler can keep the loop in SSE registers.
  float s[4] = {0.f, 0.f, 0.f, 0.f};
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    for (int k = 0; k < 4; ++k) {
      const float d = a[i + k] - b[i + k];
      s[k] += d * d;
    }
  }
  float r = (s[0] + s[1]) + (s[2] + s[3]);
  for (; i < n; ++i) r += (a[i] - b[i]) * (a[i] - b[i]);
  return r;
}

__attribute__((target("avx2,fma"))) float SquaredL2Avx2(const float* a, const float* b, int n) {
  // Four accumulators hide the FMA latency (one chain would be latency-bound).
  __m256 acc0 = _mm256_setzero_ps(), acc1 = _mm256_setzero_ps();
  __m256 acc2 = _mm256_setzero_ps(), acc3 = _mm256_setzero_ps();
  int i = 0;
  for (; i + 32 <= n; i += 32) {
    const __m256 d0 = _mm256_sub_ps(_mm256_loadu_ps(a + i), _mm256_loadu_ps(b + i));
    const __m256 d1 = _mm256_sub_ps(_mm256_loadu_ps(a + i + 8), _mm256_loadu_ps(b + i + 8));
    const __m256 d2 = _mm256_sub_ps(_mm256_loadu_ps(a + i + 16), _mm256_loadu_ps(b + i + 16));
    const __m256 d3 = _mm256_sub_ps(_mm256_loadu_ps(a + i + 24), _mm256_loadu_ps(b + i + 24));
    acc0 = _mm256_fmadd_ps(d0, d0, acc0);
    acc1 = _mm256_fmadd_ps(d1, d1, acc1);
    acc2 = _mm256_fmadd_ps(d2, d2, acc2);
    acc3 = _mm256_fmadd_ps(d3, d3, acc3);
  }
  acc0 = _mm256_add_ps(acc0, acc2);
  acc1 = _mm256_add_ps(acc1, acc3);
  for (; i + 8 <= n; i += 8) {
    const __m256 d0 = _mm256_sub_ps(_mm256_loadu_ps(a + i), _mm256_loadu_ps(b + i));
    acc0 = _mm256_fmadd_ps(d0, d0, acc0);
  }
  acc0 = _mm256_add_ps(acc0, acc1);
  const __m128 lo = _mm256_castps256_ps128(acc0), hi = _mm256_extractf128_ps(acc0, 1);
  __m128 s = _mm_add_ps(lo, hi);
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_shuffle_ps(s, s, 0x55));
  float r = _mm_cvtss_f32(s);
  for (; i < n; ++i) r += (a[i] - b[i]) * (a[i] - b[i]);
  return r;
}

using DistanceFn = float (*)(const float*, const float*, int);

DistanceFn PickDistance() {
  return (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) ? SquaredL2Avx2
                                                                           : SquaredL2Scalar;
}

}  // namespace

float SquaredL2(const float* a, const float* b, int n) {
  static const DistanceFn fn = PickDistance();  // constant CPU dispatch, no mutable state
  return fn(a, b, n);
}

}  // namespace jr
