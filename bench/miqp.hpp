// The paper's MIQP baseline: the gait planner's problem with the contacts as
// binaries, solved by Bonmin (branch and bound over Ipopt QPs). Contacts
// couple to the inputs by big-M constraints (a swing leg's force is zero,
// a stance foot's velocity is zero), the minimum swing time is linear in the
// binaries, and the dynamics are the mode-independent linearisation
// (MpcSettings::linearization = fixed) that the enumeration shares, so that
// on the same problem the two must find the same optimum.
//
// Scope: the paper's planner (no reach or support rule: PlannerSettings
// max_reach < 0, min_stance_legs < 0). Only built when Bonmin is found
// (coinor-libbonmin-dev).
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "legged/model/contact.hpp"
#include "legged/gait/gait_planner.hpp"
#include "legged/mpc/reference.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"

namespace bench {

struct MiqpOptions {
  std::string algorithm = "B-BB";  // B-BB (reference) or B-QG; others abort on Debian's Cbc
  double time_limit = 600;         // s
  // An upper bound on the optimum (e.g. the cost of a known sequence, such as
  // the MCTS plan's): Bonmin prunes every node whose relaxation is above it.
  // The optimum is still exact as long as the bound is not below it.
  double cutoff = 0;  // 0: none
  int log_level = 0;  // Bonmin's bb_log_level
};

struct MiqpResult {
  bool solved = false;  // an optimum was proven
  std::string status;   // Bonmin's answer, or the error
  std::vector<legged::ContactMode> best;
  double cost = 0;  // the MIQP objective at its optimum
  std::chrono::nanoseconds time{0};
};

// Throws std::invalid_argument when `settings` asks for rules the MIQP does
// not model or for the per-mode linearisation.
MiqpResult solve_miqp(const legged::RobotModel& robot, const legged::PlannerSettings& settings,
                      const legged::BodyState& state, const legged::SwingClock& clock,
                      const legged::VelocityCommand& command, const MiqpOptions& options = {},
                      const legged::ReferenceSettings& reference = {});

}  // namespace bench
