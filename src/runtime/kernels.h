// Dense-layer kernels built for AVX-512 in a translation unit of their own, so that the default
// (AVX2) build can still use them on machines that have AVX-512. The unit holds intrinsics and
// plain loops only: no inline function shared with the rest of the library is compiled with
// AVX-512, so nothing of it can run on a machine without.
#pragma once

namespace ft::kernels {

/// True when this CPU runs AVX-512F and the library was built with the AVX-512 kernels.
bool have_avx512() noexcept;

/// y = W x + b for a batch, all column-major: W is rows x cols, x is cols x frames, y is rows x
/// frames. rows a multiple of 16, frames a multiple of 4; (rows, cols) one of (64, 15), (64, 64),
/// (16, 64), (32, 64), (48, 64). Returns false (and writes nothing) for any other shape or when
/// AVX-512 is missing.
bool dense_batch_avx512(const float* w, const float* b, const float* x, float* y, int rows, int cols, int frames) noexcept;

/// ELU in place on n floats (n a multiple of 16): x > 0 ? x : exp(x) - 1, with the exp of
/// Eigen 3.4 (the same Cephes polynomial, so the same values as apply_activation) in 16 lanes and
/// with one scalef for the power of two. Returns false (and changes nothing) when AVX-512 is missing.
bool elu_avx512(float* x, int n) noexcept;

}  // namespace ft::kernels
