// The MPC problem's constraint rows (CondensedProblem::Impl,
// condensed_problem_impl.hpp): per stance foot its friction pyramid and
// normal force limit, per swing foot its speed bounds, on the active inputs.
#include "condensed_problem_impl.hpp"

namespace legged {

void CondensedProblem::Impl::build_constraints() {
  constraints.clear();
  const double mu = robot.friction * settings.friction_fraction, f_max = robot.max_normal_force,
               v_max = settings.max_foot_speed;
  for (const InputBlock& b : blocks) {
    if (b.force >= 0) {
      const int o = b.force;
      constraints.push_back({{o + 2, o}, {mu, -1.0}, 0.0});  // mu fz - fx >= 0
      constraints.push_back({{o + 2, o}, {mu, 1.0}, 0.0});   // mu fz + fx >= 0
      constraints.push_back({{o + 2, o + 1}, {mu, -1.0}, 0.0});
      constraints.push_back({{o + 2, o + 1}, {mu, 1.0}, 0.0});
      constraints.push_back({{o + 2, -1}, {-1.0, 0.0}, -f_max});  // fz <= f_max
    }
    if (b.velocity >= 0) {
      for (int a = 0; a < 2; ++a) {
        constraints.push_back({{b.velocity + a, -1}, {1.0, 0.0}, -v_max});
        constraints.push_back({{b.velocity + a, -1}, {-1.0, 0.0}, -v_max});
      }
    }
  }
}

}  // namespace legged
