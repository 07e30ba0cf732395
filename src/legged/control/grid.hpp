// Which step of a time grid covers an instant (private to the controller):
// the one rule its parts share, for a schedule's modes, a solution's steps
// and the gait source's periods.
#pragma once

#include <cmath>

namespace legged::detail {

// The step k of the grid that starts at `start` with steps of `dt` for which
// start + k dt <= t < start + (k + 1) dt, an instant short of a step's start
// by under a millionth of a step counting as in it (instants are sums of
// steps, off by rounding). Negative before `start`, unbounded past the
// grid's end: the caller clamps or tests.
inline double step_covering(double t, double start, double dt) { return std::floor((t - start) / dt + 1e-6); }

}  // namespace legged::detail
