/// @file
/// How many legs a robot may have: the size of every per-leg array.
#pragma once

namespace legged {

/// Fewest legs a robot may have.
inline constexpr int min_legs = 2;
/// Most legs a robot may have (the size of the per-leg arrays, and of a ContactMode).
inline constexpr int max_legs = 6;

}  // namespace legged
