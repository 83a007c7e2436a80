// The fixed-size networks of the real-time tracker (RTNeural style): 15-64-64-64-Out with every
// size known at compile time, weights owned by the model, and the dense layers as column sweeps
// kept in AVX registers. One frame at a time uses the AVX2 kernels of the build; batches use the
// AVX-512 kernels of kernels_avx512.cpp where the CPU has them (chosen at run time), else AVX2.
// Internal to the runtime (src/runtime): tracker.cpp is its one user.
#pragma once
#include <Eigen/Core>
#include <immintrin.h>

#include <stdexcept>
#include <string>

#include "fingertrack/core/mlp.h"
#include "runtime/kernels.h"

namespace ft::kernels {

inline constexpr int kH = 64;
using V15 = Eigen::Matrix<float, 15, 1>;
using VH = Eigen::Matrix<float, kH, 1>;

// 15-64-64-64-Out with sizes fixed at compile time (RTNeural style).
// Register widths for the single-frame kernel: L floats per register.
#if defined(__AVX512F__)
struct Zmm {
  static constexpr int L = 16;
  using Reg = __m512;
  static Reg load(const float* p) noexcept { return _mm512_loadu_ps(p); }
  static Reg set1(float v) noexcept { return _mm512_set1_ps(v); }
  static Reg fma(Reg a, Reg b, Reg c) noexcept { return _mm512_fmadd_ps(a, b, c); }
  static void store(float* p, Reg v) noexcept { _mm512_storeu_ps(p, v); }
};
#endif
#if defined(__AVX2__) && defined(__FMA__)
struct Ymm {
  static constexpr int L = 8;
  using Reg = __m256;
  static Reg load(const float* p) noexcept { return _mm256_loadu_ps(p); }
  static Reg set1(float v) noexcept { return _mm256_set1_ps(v); }
  static Reg fma(Reg a, Reg b, Reg c) noexcept { return _mm256_fmadd_ps(a, b, c); }
  static void store(float* p, Reg v) noexcept { _mm256_storeu_ps(p, v); }
};
#endif

template <int Out>
struct FixedMlp {
  Eigen::Matrix<float, kH, 15> w0;
  Eigen::Matrix<float, kH, kH> w1, w2;
  Eigen::Matrix<float, Out, kH> w3;
  VH b0, b1, b2;
  Eigen::Matrix<float, Out, 1> b3;
  Activation act = Activation::Elu;

  /// Whether m is a 15-64-64-64-Out network, the one shape this kernel runs.
  static bool fits(const MlpWeights& m) noexcept {
    return m.layers.size() == 4 && m.inputs() == 15 && m.outputs() == Out && m.layers[0].w.rows() == kH && m.layers[1].w.rows() == kH &&
           m.layers[2].w.rows() == kH;
  }
  void load(const MlpWeights& m, const char* what) {
    if (!fits(m))
      throw std::invalid_argument(std::string("the real-time tracker needs a 15-64-64-64-") + std::to_string(Out) + " " + what);
    w0 = m.layers[0].w, w1 = m.layers[1].w, w2 = m.layers[2].w, w3 = m.layers[3].w;
    b0 = m.layers[0].b, b1 = m.layers[1].b, b2 = m.layers[2].b, b3 = m.layers[3].b;
    act = m.hidden;
    w3p.template topRows<Out>() = w3;
    b3p.template topRows<Out>() = b3;
  }
  // The hidden activation; ELU in AVX-512 where the CPU has it (kernels_avx512.cpp), the same values.
  template <class M>
  void activate(M& m) const noexcept {
    if (act == Activation::Elu && kernels::elu_avx512(m.data(), static_cast<int>(m.size()))) return;
    apply_activation(act, m);
  }
  // y = W x + b as a sum of columns (W column-major). With AVX2 and FMA the outputs stay in
  // registers, eight rows per register, while the columns stream through.
  // y = W x + b in registers of one width V (Zmm, Ymm below): the R outputs stay in R / V::L
  // registers while the columns of W stream through.
  template <class V, int R, int C>
  static void dense_simd(const Eigen::Matrix<float, R, C>& w, const Eigen::Matrix<float, R, 1>& b, const Eigen::Matrix<float, C, 1>& x,
                         Eigen::Matrix<float, R, 1>& y) noexcept {
    constexpr int P = R / V::L;
    typename V::Reg acc[P];
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) acc[p] = V::load(b.data() + V::L * p);
    const float* col = w.data();
#pragma GCC unroll 4
    for (int c = 0; c < C; ++c, col += R) {
      const auto xc = V::set1(x[c]);
#pragma GCC unroll 8
      for (int p = 0; p < P; ++p) acc[p] = V::fma(V::load(col + V::L * p), xc, acc[p]);
    }
#pragma GCC unroll 8
    for (int p = 0; p < P; ++p) V::store(y.data() + V::L * p, acc[p]);
  }
  template <int R, int C>
  static void dense(const Eigen::Matrix<float, R, C>& w, const Eigen::Matrix<float, R, 1>& b, const Eigen::Matrix<float, C, 1>& x,
                    Eigen::Matrix<float, R, 1>& y) noexcept {
#if defined(__AVX512F__)
    if constexpr (R % 16 == 0 && R <= 64) return dense_simd<Zmm>(w, b, x, y);
#endif
#if defined(__AVX2__) && defined(__FMA__)
    if constexpr (R % 8 == 0 && R <= 64) return dense_simd<Ymm>(w, b, x, y);
#endif
    y = b;
    for (int c = 0; c < C; ++c) y.noalias() += w.col(c) * x[c];
  }
  // A batch of B inputs (one per column) as matrix products; h and g are scratch.
  // Y = W X + b for a batch (one column per frame). With AVX2/FMA, blocks of 16 rows x 4
  // frames stay in eight registers while the columns of W stream through: each weight loaded
  // serves four frames (one frame at a time is bound by reading the weights from L2).
  template <int R, int C, int B, class Y>
  static void dense_batch(const Eigen::Matrix<float, R, C>& w, const Eigen::Matrix<float, R, 1>& b, const Eigen::Matrix<float, C, B>& x,
                          Y&& y) noexcept {
    static_assert(std::decay_t<Y>::RowsAtCompileTime == R && std::decay_t<Y>::ColsAtCompileTime == B);
    // AVX-512 where the CPU has it, also in the default (AVX2) build: 32 rows x 4 frames in
    // registers (src/runtime/kernels_avx512.cpp).
    if constexpr (R % 16 == 0 && B % 4 == 0) {
      if (kernels::dense_batch_avx512(w.data(), b.data(), x.data(), y.data(), R, C, B)) return;
    }
#if defined(__AVX2__) && defined(__FMA__)
    if constexpr (R % 16 == 0 && B % 4 == 0) {
      for (int f = 0; f < B; f += 4) {
        const float* x0 = x.data() + C * f;
        for (int r = 0; r < R; r += 16) {
          __m256 a00 = _mm256_loadu_ps(b.data() + r), a01 = _mm256_loadu_ps(b.data() + r + 8);
          __m256 a10 = a00, a11 = a01, a20 = a00, a21 = a01, a30 = a00, a31 = a01;
          const float* col = w.data() + r;
#pragma GCC unroll 4
          for (int c = 0; c < C; ++c, col += R) {
            const __m256 w0 = _mm256_loadu_ps(col), w1 = _mm256_loadu_ps(col + 8);
            const __m256 v0 = _mm256_broadcast_ss(x0 + c), v1 = _mm256_broadcast_ss(x0 + C + c);
            const __m256 v2 = _mm256_broadcast_ss(x0 + 2 * C + c), v3 = _mm256_broadcast_ss(x0 + 3 * C + c);
            a00 = _mm256_fmadd_ps(w0, v0, a00), a01 = _mm256_fmadd_ps(w1, v0, a01);
            a10 = _mm256_fmadd_ps(w0, v1, a10), a11 = _mm256_fmadd_ps(w1, v1, a11);
            a20 = _mm256_fmadd_ps(w0, v2, a20), a21 = _mm256_fmadd_ps(w1, v2, a21);
            a30 = _mm256_fmadd_ps(w0, v3, a30), a31 = _mm256_fmadd_ps(w1, v3, a31);
          }
          float* out = y.data() + R * f + r;
          _mm256_storeu_ps(out, a00), _mm256_storeu_ps(out + 8, a01);
          _mm256_storeu_ps(out + R, a10), _mm256_storeu_ps(out + R + 8, a11);
          _mm256_storeu_ps(out + 2 * R, a20), _mm256_storeu_ps(out + 2 * R + 8, a21);
          _mm256_storeu_ps(out + 3 * R, a30), _mm256_storeu_ps(out + 3 * R + 8, a31);
        }
      }
      return;
    }
#endif
    y.noalias() = w * x;
    y.colwise() += b;
  }
  // pad: scratch of at least OutPad x B floats for the padded output layer.
  template <int B>
  void forward_batch(const Eigen::Matrix<float, 15, B>& x, Eigen::Matrix<float, Out, B>& y, Eigen::Matrix<float, kH, B>& h,
                     Eigen::Matrix<float, kH, B>& g, float* pad) const noexcept {
    dense_batch(w0, b0, x, h);
    activate(h);
    dense_batch(w1, b1, h, g);
    activate(g);
    dense_batch(w2, b2, g, h);
    activate(h);
    if constexpr (Out % 16 == 0) {
      dense_batch(w3, b3, h, y);
    } else {
      // The output layer padded with zero rows to a multiple of 16, so the kernel covers it too.
      Eigen::Map<Eigen::Matrix<float, OutPad, B>> yp(pad);
      dense_batch(w3p, b3p, h, yp);
      y = yp.template topRows<Out>();
    }
  }
  static constexpr int OutPad = (Out + 15) / 16 * 16;
  Eigen::Matrix<float, OutPad, kH> w3p = Eigen::Matrix<float, OutPad, kH>::Zero();
  Eigen::Matrix<float, OutPad, 1> b3p = Eigen::Matrix<float, OutPad, 1>::Zero();
  void forward(const V15& x, Eigen::Matrix<float, Out, 1>& y) const noexcept {
    VH h, g;
    dense(w0, b0, x, h);
    activate(h);
    dense(w1, b1, h, g);
    activate(g);
    dense(w2, b2, g, h);
    activate(h);
    if constexpr (Out % 8 == 0) {
      dense(w3, b3, h, y);
    } else {
      // 25 and 45 outputs: the zero-padded layer keeps to the vector kernel.
      Eigen::Matrix<float, OutPad, 1> yp;
      dense(w3p, b3p, h, yp);
      y = yp.template topRows<Out>();
    }
  }
};

}  // namespace ft::kernels
