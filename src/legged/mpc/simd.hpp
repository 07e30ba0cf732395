// Small fixed-width vectors for the MPC's hand-written kernels (the
// Cholesky's panels, the condensing's sums, the QP's triangular solves).
#pragma once

#include <cstddef>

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

// Calls tile(i, from) for tiles of R rows [i, i + R) covering the rows
// [first, n), R apart; the last one ends at n and may overlap the one before
// it: `from` is where the rows not yet stored begin. n - first >= R.
template <int R, class Tile>
inline void for_row_tiles(std::ptrdiff_t first, std::ptrdiff_t n, Tile&& tile) {
  std::ptrdiff_t i = first;
  for (; i + R <= n; i += R) tile(i, i);
  if (i < n) tile(n - R, i);
}

// Stores a tile's rows [i, i + R) of the four columns c0.. of the
// column-major a (column stride ld): from row `from` on, and on or below the
// diagonal only.
template <int R>
inline void store_lower_tile(double* a, std::ptrdiff_t ld, std::ptrdiff_t c0, std::ptrdiff_t i, std::ptrdiff_t from,
                             const typename Vec<R>::type (&tile)[4]) {
  if (i >= from && i >= c0 + 3) {
    for (int q = 0; q < 4; ++q) __builtin_memcpy(a + i + (c0 + q) * ld, &tile[q], sizeof tile[q]);
    return;
  }
  for (int q = 0; q < 4; ++q) {
    double* col = a + (c0 + q) * ld;
    for (int r = 0; r < R; ++r)
      if (i + r >= from && i + r >= c0 + q) col[i + r] = tile[q][r];
  }
}

}  // namespace legged::detail::simd
