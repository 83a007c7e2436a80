// Compiled with -march=x86-64-v4 (see CMakeLists.txt); called only when have_avx512().
#include "runtime/kernels.h"

#if defined(FINGERTRACK_AVX512_KERNELS)
#include <immintrin.h>
#endif

namespace ft::kernels {

#if defined(FINGERTRACK_AVX512_KERNELS)
namespace {

// Blocks of 32 rows (two registers) x 4 frames, a 16-row block for the rest: each weight loaded
// from L2 serves four frames, and the eight accumulators stay in registers.
template <int R, int C>
void dense(const float* w, const float* b, const float* x, float* y, int frames) noexcept {
  for (int f = 0; f < frames; f += 4) {
    const float* x0 = x + C * f;
    int r = 0;
    for (; r + 32 <= R; r += 32) {
      __m512 a00 = _mm512_loadu_ps(b + r), a01 = _mm512_loadu_ps(b + r + 16);
      __m512 a10 = a00, a11 = a01, a20 = a00, a21 = a01, a30 = a00, a31 = a01;
      const float* col = w + r;
#pragma GCC unroll 4
      for (int c = 0; c < C; ++c, col += R) {
        const __m512 w0 = _mm512_loadu_ps(col), w1 = _mm512_loadu_ps(col + 16);
        const __m512 v0 = _mm512_set1_ps(x0[c]), v1 = _mm512_set1_ps(x0[C + c]);
        const __m512 v2 = _mm512_set1_ps(x0[2 * C + c]), v3 = _mm512_set1_ps(x0[3 * C + c]);
        a00 = _mm512_fmadd_ps(w0, v0, a00), a01 = _mm512_fmadd_ps(w1, v0, a01);
        a10 = _mm512_fmadd_ps(w0, v1, a10), a11 = _mm512_fmadd_ps(w1, v1, a11);
        a20 = _mm512_fmadd_ps(w0, v2, a20), a21 = _mm512_fmadd_ps(w1, v2, a21);
        a30 = _mm512_fmadd_ps(w0, v3, a30), a31 = _mm512_fmadd_ps(w1, v3, a31);
      }
      float* out = y + R * f + r;
      _mm512_storeu_ps(out, a00), _mm512_storeu_ps(out + 16, a01);
      _mm512_storeu_ps(out + R, a10), _mm512_storeu_ps(out + R + 16, a11);
      _mm512_storeu_ps(out + 2 * R, a20), _mm512_storeu_ps(out + 2 * R + 16, a21);
      _mm512_storeu_ps(out + 3 * R, a30), _mm512_storeu_ps(out + 3 * R + 16, a31);
    }
    for (; r < R; r += 16) {
      __m512 a0 = _mm512_loadu_ps(b + r), a1 = a0, a2 = a0, a3 = a0;
      const float* col = w + r;
#pragma GCC unroll 4
      for (int c = 0; c < C; ++c, col += R) {
        const __m512 w0 = _mm512_loadu_ps(col);
        a0 = _mm512_fmadd_ps(w0, _mm512_set1_ps(x0[c]), a0);
        a1 = _mm512_fmadd_ps(w0, _mm512_set1_ps(x0[C + c]), a1);
        a2 = _mm512_fmadd_ps(w0, _mm512_set1_ps(x0[2 * C + c]), a2);
        a3 = _mm512_fmadd_ps(w0, _mm512_set1_ps(x0[3 * C + c]), a3);
      }
      float* out = y + R * f + r;
      _mm512_storeu_ps(out, a0), _mm512_storeu_ps(out + R, a1), _mm512_storeu_ps(out + 2 * R, a2), _mm512_storeu_ps(out + 3 * R, a3);
    }
  }
}

// Eigen 3.4's pexp_float step for step (GenericPacketMathFunctions.h), with scalef for pldexp:
// both give y * 2^m exactly wherever the result is a normal float.
inline __m512 elu16(__m512 x) noexcept {
  const __m512 zero = _mm512_setzero_ps();
  const __m512 v = _mm512_max_ps(_mm512_min_ps(x, zero), _mm512_set1_ps(-88.723f));
  const __m512 m = _mm512_roundscale_ps(_mm512_fmadd_ps(v, _mm512_set1_ps(1.44269504088896341f), _mm512_set1_ps(0.5f)),
                                        _MM_FROUND_TO_NEG_INF | _MM_FROUND_NO_EXC);
  __m512 r = _mm512_fmadd_ps(m, _mm512_set1_ps(-0.693359375f), v);
  r = _mm512_fmadd_ps(m, _mm512_set1_ps(2.12194440e-4f), r);
  const __m512 r2 = _mm512_mul_ps(r, r), r3 = _mm512_mul_ps(r2, r);
  __m512 y = _mm512_fmadd_ps(_mm512_set1_ps(1.9875691500E-4f), r, _mm512_set1_ps(1.3981999507E-3f));
  __m512 y1 = _mm512_fmadd_ps(_mm512_set1_ps(4.1665795894E-2f), r, _mm512_set1_ps(1.6666665459E-1f));
  const __m512 y2 = _mm512_add_ps(r, _mm512_set1_ps(1.0f));
  y = _mm512_fmadd_ps(y, r, _mm512_set1_ps(8.3334519073E-3f));
  y1 = _mm512_fmadd_ps(y1, r, _mm512_set1_ps(5.0000001201E-1f));
  y = _mm512_fmadd_ps(y, r3, y1);
  y = _mm512_fmadd_ps(y, r2, y2);
  const __m512 e = _mm512_scalef_ps(y, m);
  return _mm512_mask_blend_ps(_mm512_cmp_ps_mask(x, zero, _CMP_GT_OQ), _mm512_sub_ps(e, _mm512_set1_ps(1.0f)), x);
}

bool detect() noexcept {
  __builtin_cpu_init();  // needed before __builtin_cpu_supports during static initialisation
  return __builtin_cpu_supports("avx512f");
}
const bool kHave = detect();

}  // namespace

bool have_avx512() noexcept { return kHave; }

bool dense_batch_avx512(const float* w, const float* b, const float* x, float* y, int rows, int cols, int frames) noexcept {
  if (!kHave || frames % 4 != 0) return false;
  switch (rows * 1000 + cols) {
    case 64015: dense<64, 15>(w, b, x, y, frames); return true;
    case 64064: dense<64, 64>(w, b, x, y, frames); return true;
    case 16064: dense<16, 64>(w, b, x, y, frames); return true;
    case 32064: dense<32, 64>(w, b, x, y, frames); return true;
    case 48064: dense<48, 64>(w, b, x, y, frames); return true;
    default: return false;
  }
}

bool elu_avx512(float* x, int n) noexcept {
  if (!kHave || n % 16 != 0) return false;
  for (int i = 0; i < n; i += 16) _mm512_storeu_ps(x + i, elu16(_mm512_loadu_ps(x + i)));
  return true;
}

#else

bool have_avx512() noexcept { return false; }
bool elu_avx512(float*, int) noexcept { return false; }
bool dense_batch_avx512(const float*, const float*, const float*, float*, int, int, int) noexcept { return false; }

#endif

}  // namespace ft::kernels
