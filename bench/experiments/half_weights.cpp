// A throw-away measurement kept so that its figures can be reproduced (docs/performance.md,
// "Half the time per frame"): the dense layers of networks of the two shipped shapes with random
// weights, fp32 against fp16 weights converted in the loop, AVX-512 with 8 accumulators, ReLU.
// Not part of the build: g++ -O3 -march=native -std=c++20 bench/experiments/half_weights.cpp -o /tmp/hw && /tmp/hw
#include <immintrin.h>
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <vector>
// y[R] = W[R x C] x + b, W column-major, T the weights' type (float, or uint16_t holding fp16
// converted in the loop); 8 accumulators: R/16 registers x 2 column chains (R <= 64).
template <class T>
__attribute__((always_inline)) inline __m512 load16(const T* p) {
  if constexpr (sizeof(T) == 4) return _mm512_loadu_ps(reinterpret_cast<const float*>(p));
  else return _mm512_cvtph_ps(_mm256_loadu_si256(reinterpret_cast<const __m256i*>(p)));
}
template <int R, int C, class T>
__attribute__((always_inline)) inline void dense(const T* w, const float* b, const float* x, float* y) {
  constexpr int P = (R + 15) / 16;
  __m512 a[P], c2[P];
  for (int p = 0; p < P; ++p) a[p] = _mm512_loadu_ps(b + 16 * p), c2[p] = _mm512_setzero_ps();
  int c = 0;
#pragma GCC unroll 4
  for (; c + 1 < C; c += 2) {
    const __m512 x0 = _mm512_set1_ps(x[c]), x1 = _mm512_set1_ps(x[c + 1]);
    for (int p = 0; p < P; ++p) {
      a[p] = _mm512_fmadd_ps(load16(w + R * c + 16 * p), x0, a[p]);
      c2[p] = _mm512_fmadd_ps(load16(w + R * (c + 1) + 16 * p), x1, c2[p]);
    }
  }
  if (c < C) { const __m512 x0 = _mm512_set1_ps(x[c]); for (int p = 0; p < P; ++p) a[p] = _mm512_fmadd_ps(load16(w + R * c + 16 * p), x0, a[p]); }
  for (int p = 0; p < P; ++p) _mm512_storeu_ps(y + 16 * p, _mm512_add_ps(a[p], c2[p]));
}
inline void relu(float* v, int n) { for (int i = 0; i < n; i += 16) _mm512_storeu_ps(v + i, _mm512_max_ps(_mm512_loadu_ps(v + i), _mm512_setzero_ps())); }
template <int Out, class T> struct Net { T *w0, *w1, *w2, *w3; float *b0, *b1, *b2, *b3; };
template <int Out, class T> Net<Out, T> make(char*& arena) {
  Net<Out, T> n; auto take = [&](size_t cnt, auto*& p) { p = (std::remove_reference_t<decltype(p)>)arena; arena += ((cnt * sizeof(*p) + 63) / 64) * 64; for (size_t i = 0; i < cnt; ++i) { if constexpr (sizeof(*p) == 2) ((uint16_t*)p)[i] = _cvtss_sh((rand() / (float)RAND_MAX - 0.5f) * 0.2f, 0); else ((float*)p)[i] = (rand() / (float)RAND_MAX - 0.5f) * 0.2f; } };
  constexpr int OP = (Out + 15) / 16 * 16;
  take(64 * 15, n.w0); take(64, n.b0); take(64 * 64, n.w1); take(64, n.b1); take(64 * 64, n.w2); take(64, n.b2); take(OP * 64, n.w3); take(OP, n.b3);
  return n;
}
template <int Out, class T> void run(const Net<Out, T>& n, const float* x, float* y) {
  alignas(64) float h[64], g[64];
  constexpr int OP = (Out + 15) / 16 * 16;
  dense<64, 15>(n.w0, n.b0, x, h); relu(h, 64); dense<64, 64>(n.w1, n.b1, h, g); relu(g, 64); dense<64, 64>(n.w2, n.b2, g, h); relu(h, 64); dense<OP, 64>(n.w3, n.b3, h, y);
}
template <class T> void bench(const char* name) {
  char* arena = (char*)aligned_alloc(64, 1 << 20); char* a = arena;
  auto L = make<25, T>(a); auto P = make<45, T>(a);
  printf("%s: %zu bytes\n", name, (size_t)(a - arena));
  alignas(64) float x[16] = {0.1f, 0.2f}, y1[64], y2[64];
  for (int mode = 0; mode < 3; ++mode) {
    double best = 1e9;
    for (int rep = 0; rep < 7; ++rep) {
      const int N = 200000; auto t0 = std::chrono::steady_clock::now();
      for (int i = 0; i < N; ++i) { if (mode != 1) run(L, x, y1); if (mode != 0) run(P, x, y2); x[0] = y1[0] * 1e-3f + y2[0] * 1e-3f; asm volatile("" ::: "memory"); }
      double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count() / N; if (ns < best) best = ns;
    }
    printf("  %s %.0f ns\n", mode == 0 ? "labeller" : mode == 1 ? "pose" : "both", best);
  }
}
int main() { bench<float>("fp32"); bench<uint16_t>("fp16"); }
