// The swing planner (private to the controller): which feet are in the
// air, each one's swing from lift-off to its touchdown, and where it aims.
// A swing starts when the mode executed lifts its leg and ends when the mode
// puts it down; its target is the MPC solution's foot at the touchdown the
// schedule plans (within reach of the hip where the solution has the body
// then), on the ground; its duration lasts to that touchdown. After a swing
// the leg counts as landed only once its foot has touched (a late
// touchdown keeps reaching down instead of pushing a force into the air).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>

#include "jobs.hpp"
#include "legged/control/leg_laws.hpp"
#include "legged/model/contact.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/mpc/mpc_solution.hpp"
#include "legged/mpc/reference.hpp"

namespace legged::detail {

class SwingPlanner {
 public:
  static constexpr double eps = 1e-6;  // s

  struct Swing {
    bool active = false;
    double lift_off = 0;         // s (controller time)
    SwingTrajectory trajectory;  // world frame, foot contact point
    // The foot has touched the ground since its stance began.
    bool landed = true;
  };
  struct Settings {
    double dt = 0.02;               // s, the MPC's grid
    int mpc_steps = 20;             // the MPC's horizon
    double height = 0.08;           // m, apex above the higher end
    double max_reach = -1;          // m, a target's horizontal distance from its hip at touchdown (<= 0: none)
    double ground_height = 0;       // m
    double touchdown_depth = 0.03;  // m (negative: a stance leg counts as landed at once)
  };

  SwingPlanner(const RobotModel& robot, const Settings& settings) : robot_(&robot), settings_(settings) {}

  // From t on the robot executes `next`: swings start (from where `body`
  // has the foot) and end.
  void execute(const BodyState& body, double t, const ContactMode& next);
  // Stance legs whose foot touched (or that do not wait for it) are landed.
  void note_contacts(const ContactMode& executing, const std::array<bool, max_legs>& contact, bool has_contact);

  // Aims every active swing at t. `mode_at(t)` is the mode scheduled then,
  // `end` the instant the schedules end; `solution` (computed for `effect`)
  // the MPC's, or nullptr to aim at the reference's footholds (`reference`),
  // or where the swing already aims without either.
  template <class ModeAt>
  void aim(double t, double end, const MpcSolution* solution, double effect, const Reference& reference,
           ModeAt&& mode_at) {
    const double dt = settings_.dt;
    const int last = std::max(1, static_cast<int>(std::ceil((end - t) / dt - eps)));
    const double base = std::max(0.0, std::round((t - effect) / dt));
    for (int i = 0; i < robot_->leg_count(); ++i) {
      Swing& s = swings_[static_cast<std::size_t>(i)];
      if (!s.active) continue;
      int k = 1;
      while (k <= last && !mode_at(t + k * dt).stance(i)) ++k;  // at `last` the schedule has ended: stance
      s.trajectory.duration = std::max(t + k * dt - s.lift_off, 2 * dt);
      const auto kk = static_cast<std::size_t>(std::min(base + k, static_cast<double>(settings_.mpc_steps)));
      s.trajectory.target = target(i, kk, solution, reference, s.trajectory.target);
    }
  }

  // Each foot at `at`: on its swing trajectory, or where `body` has it.
  void forecast(const BodyState& body, double at, FootForecast& f) const;

  [[nodiscard]] const Swing& operator[](int leg) const { return swings_[static_cast<std::size_t>(leg)]; }
  [[nodiscard]] const Settings& settings() const noexcept { return settings_; }

 private:
  [[nodiscard]] Vec3 target(int leg, std::size_t step, const MpcSolution* solution, const Reference& reference,
                            const Vec3& current) const;

  const RobotModel* robot_;
  Settings settings_;
  std::array<Swing, max_legs> swings_{};
};

}  // namespace legged::detail
