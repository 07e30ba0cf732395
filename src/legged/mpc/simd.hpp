// Small fixed-width vectors for the MPC's hand-written kernels (the
// Cholesky's panels, the condensing's sums, the QP's triangular solves).
#pragma once

namespace legged::detail::simd {

// R doubles as one value (GCC/Clang vector extension): whatever the
// target's vector width, the compiler keeps them in registers. The tile
// is eight rows where the target has 16 vector registers of four doubles or
// more (AVX), four where it has SSE2's two-double ones: measured, eight rows
// on SSE2 spill and lose to the unblocked path.
#if defined(__AVX__)
constexpr int tile_rows = 8;
#else
constexpr int tile_rows = 4;
#endif
template <int R>
struct Vec {
  typedef double type __attribute__((vector_size(R * sizeof(double))));
};
}  // namespace legged::detail::simd
