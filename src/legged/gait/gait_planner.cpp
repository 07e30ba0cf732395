#include "legged/gait/gait_planner.hpp"

#include <mcts/search.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "gait_domain.hpp"
#include "legged/model/settings_error.hpp"

namespace legged {

using detail::GaitDomain;
using detail::GaitNode;

void PlannerSettings::validate() const {
  require(horizon >= 1 && horizon <= max_horizon, "PlannerSettings::horizon",
          "must be 1.." + std::to_string(max_horizon) + " (got " + std::to_string(horizon) + ")");
  require(std::isfinite(dt) && dt >= 0 && dt <= 10, "PlannerSettings::dt",
          "must be a number of seconds in (0, 10] (0: the robot's)");
  require(std::isfinite(min_swing_time) && min_swing_time >= 0 && min_swing_time <= 10,
          "PlannerSettings::min_swing_time", "must be a number of seconds in (0, 10] (0: the robot's)");
  require(std::isfinite(contact_cost) && contact_cost >= 0 && contact_cost <= 1e6, "PlannerSettings::contact_cost",
          "must be a number in [0, 1e6]");
  // A plan is bounded by its iterations: 0 is mcts::Budget's "no limit",
  // with which every plan searched until its selection reached the horizon
  // (measured in walk at 0.5 m/s: up to 25,000 MPC solves a plan instead of
  // about 1,000, seconds each), and so did a count beyond what a plan can use.
  require(budget.max_iterations >= 1 && budget.max_iterations <= 100'000, "PlannerSettings::budget.max_iterations",
          "must be 1..100000 (0 would be no limit: every plan searching until it reaches the horizon; got " +
              std::to_string(budget.max_iterations) + ")");
  require(budget.time_limit.count() >= 0, "PlannerSettings::budget.time_limit", "must be >= 0 (0: none)");
  require(!std::isnan(reuse_max_velocity_error) && std::isfinite(reuse_max_velocity_error),
          "PlannerSettings::reuse_max_velocity_error",
          "must be a finite number of m/s (0: the robot's, negative: off)");
  require(std::isfinite(failed_solve_cost) && failed_solve_cost > 0, "PlannerSettings::failed_solve_cost",
          "must be a finite number > 0");
  require(std::isfinite(max_reach), "PlannerSettings::max_reach",
          "must be a finite number of metres (0: from the leg, negative: no rule)");
  require(std::isfinite(reach_cost) && reach_cost >= 0 && reach_cost <= 1e9, "PlannerSettings::reach_cost",
          "must be a number in [0, 1e9] (J per leg and step beyond the reach)");
  // Each rollout is an MPC solve (~50 us): beyond these a plan takes minutes.
  require(search.rollouts_per_node <= 1000, "PlannerSettings::search.rollouts_per_node",
          "must be <= 1000 (each is an MPC solve; got " + std::to_string(search.rollouts_per_node) + ")");
  require(search.rollouts_per_expansion == 0, "PlannerSettings::search.rollouts_per_expansion",
          "is set by PlannerSettings::rollouts_per_expansion; leave it 0");
  require(expansion_batch <= 64, "PlannerSettings::expansion_batch",
          "must be <= 64 (a contact mode set has at most 2^6; 0: from the robot, negative: all at once)");
  require(
      rollouts_per_expansion <= 1'000'000, "PlannerSettings::rollouts_per_expansion",
      "must be <= 1000000 (0: from the robot, negative: no cap; got " + std::to_string(rollouts_per_expansion) + ")");
  try {
    search.validate();
  } catch (const std::invalid_argument& e) {
    // "mcts::Options::<field> must ...": named as this struct's field.
    const std::string what = e.what(), prefix = "mcts::Options::";
    std::string field = "PlannerSettings::search";
    if (what.rfind(prefix, 0) == 0) field += "." + what.substr(prefix.size(), what.find(' ') - prefix.size());
    throw SettingsError(field, what);
  }
  MpcSettings rollouts = mpc_settings();
  if (rollouts.dt == 0) rollouts.dt = GaitTiming::reference_tree_step;  // the robot's: checked by for_robot's user
  rollouts.validate();
}

PlannerSettings PlannerSettings::for_robot(const RobotModel& robot, double grid) const {
  PlannerSettings s = *this;
  const GaitTiming t = robot.gait_timing(grid);
  if (s.dt == 0) s.dt = t.tree_step;
  // The robot's minimum swing with a step set here: its multiple of the step.
  if (s.min_swing_time == 0) s.min_swing_time = dt == 0 ? t.min_swing : t.min_swing / t.tree_step * s.dt;
  if (s.reuse_max_velocity_error == 0) s.reuse_max_velocity_error = t.surprise_velocity;
  return s;
}

std::size_t PlannerSettings::expansion_rollouts(const RobotModel& robot) const {
  if (rollouts_per_expansion < 0) return 0;
  if (rollouts_per_expansion > 0) return static_cast<std::size_t>(rollouts_per_expansion);
  return robot.leg_count() <= 4 ? 16 * search.rollouts_per_node : 16;
}

struct GaitPlanner::Impl {
  RobotModel robot;
  PlannerSettings settings;
  mcts::Search<GaitDomain, mcts::Lcb, mcts::ExpandBatch> search;  // holds the one domain
  std::vector<ContactMode> last_plan;
  // The last plan's predicted state at the next plan (reuse_max_velocity_error).
  BodyState predicted;
  bool have_prediction = false;
  // Scratch of plan_into, kept so that warm plans do not allocate.
  mcts::Result<GaitDomain> result;
  mcts::Budget budget;  // the settings' with this plan's limits
  std::vector<ContactMode> landing, options;

  Impl(const RobotModel& r, const PlannerSettings& s)
      : robot(r),
        settings(checked(r, s)),
        search(GaitDomain(robot, settings), search_options(r, settings), mcts::Lcb{},
               mcts::ExpandBatch{settings.expansion_children(r), false}) {
    // Sized up front for a plan of the budget: every expansion creates at
    // most 2^legs children of n_sim rollouts each; a reused subtree keeps
    // fewer nodes than the tree it came from.
    const std::size_t width = std::size_t{1} << robot.leg_count();
    const std::size_t expansions = settings.budget.max_iterations > 0 ? settings.budget.max_iterations : 200;
    const std::size_t nodes = std::min<std::size_t>(2 * expansions * width + 1024, settings.search.max_nodes);
    search.reserve(nodes, width * settings.search.rollouts_per_node, static_cast<std::size_t>(settings.horizon));
    result.actions.reserve(static_cast<std::size_t>(max_horizon));
    result.best_evaluated.reserve(static_cast<std::size_t>(max_horizon));
  }

  static mcts::Options search_options(const RobotModel& robot, const PlannerSettings& s) {
    mcts::Options o = s.search;
    o.rollouts_per_expansion = s.expansion_rollouts(robot);
    return o;
  }

  static PlannerSettings checked(const RobotModel& robot, const PlannerSettings& given) {
    given.validate();
    const PlannerSettings s = given.for_robot(robot);
    s.validate();
    require(
        s.min_stance_legs <= robot.leg_count(), "PlannerSettings::min_stance_legs",
        std::to_string(s.min_stance_legs) + " is more than the robot's " + std::to_string(robot.leg_count()) + " legs");
    return s;
  }
  GaitDomain& domain() { return search.domain(); }
};

GaitPlanner::GaitPlanner(const RobotModel& robot, const PlannerSettings& settings)
    : impl_(std::make_unique<Impl>(robot, settings)) {}
GaitPlanner::~GaitPlanner() = default;
GaitPlanner::GaitPlanner(GaitPlanner&&) noexcept = default;
GaitPlanner& GaitPlanner::operator=(GaitPlanner&&) noexcept = default;
const PlannerSettings& GaitPlanner::settings() const noexcept { return impl_->settings; }

Plan GaitPlanner::plan(const BodyState& state, const SwingClock& clock, const VelocityCommand& command,
                       const ReferenceSettings& reference) {
  Plan plan;
  plan_into(state, clock, command, reference, plan);
  return plan;
}

void GaitPlanner::plan_into(const BodyState& state, const SwingClock& clock, const VelocityCommand& command,
                            const ReferenceSettings& reference, Plan& plan, const PlanLimits& limits) {
  Impl& s = *impl_;
  const PlannerSettings& settings = s.settings;
  const auto start = std::chrono::steady_clock::now();
  if (!state.finite()) throw std::invalid_argument("GaitPlanner::plan: the state is not finite");
  if (clock.mode.legs() != s.robot.leg_count())
    throw std::invalid_argument("GaitPlanner::plan: the contact clock has " + std::to_string(clock.mode.legs()) +
                                " legs, the robot " + std::to_string(s.robot.leg_count()));
  GaitDomain& domain = s.domain();

  // Tree reuse: the previous plan's first step was executed if the robot is
  // now in that contact mode.
  plan.stats = {};
  const bool as_planned =
      settings.reuse_max_velocity_error < 0 ||
      (s.have_prediction && (state.velocity - s.predicted.velocity).norm() <= settings.reuse_max_velocity_error);
  // (advance() applies the action to the old root: the situation is still
  // the last plan's when it does.)
  const bool reuse = settings.reuse_tree && as_planned && !s.last_plan.empty() && clock.mode == s.last_plan.front() &&
                     !s.search.tree().empty() && s.search.advance(s.last_plan.front());
  domain.set_situation(state, clock, reference, command, reuse ? domain.root_depth() + 1 : 0);
  plan.stats.reused_tree = reuse;
  const GaitNode& root = domain.root();

  // A candidate that random rollouts almost never draw: every leg down as
  // soon as the domain's rules allow (standing still, at 0 m/s).
  s.landing.clear();
  domain.land_all(root, s.landing, s.options);
  const double landing_cost = domain.evaluate(s.landing, 0);

  if (!reuse) s.search.reset(root);
  s.budget = settings.budget;
  s.budget.cancel = limits.stop;
  if (limits.deadline != std::chrono::steady_clock::time_point::max()) {
    const auto left =
        std::max(limits.deadline - std::chrono::steady_clock::now(), std::chrono::steady_clock::duration(1));
    const auto left_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left);
    if (s.budget.time_limit.count() <= 0 || left_ns < s.budget.time_limit) s.budget.time_limit = left_ns;
  }
  s.search.run_into(s.budget, s.result);
  const mcts::Result<GaitDomain>& r = s.result;

  // The tree's path (cut short by a deadline: completed by landing).
  plan.schedule.dt = settings.dt;
  plan.schedule.modes = r.actions;
  domain.land_all(root, plan.schedule.modes, s.options);
  plan.cost = domain.evaluate(plan.schedule.modes, 0);
  plan.stats.tree_path_cost = plan.cost;

  // The cheapest sequence evaluated: the search's best rollout or the
  // landing candidate (ties: the smaller key, so that the answer does not
  // depend on the order of evaluation).
  const std::vector<ContactMode>* best = &s.landing;
  double best_cost = landing_cost;
  if (!r.best_evaluated.empty()) {
    const double c = r.best_evaluated_value;
    if (c < best_cost || (c == best_cost && detail::pack(r.best_evaluated.data(), r.best_evaluated.size()) <
                                                detail::pack(s.landing.data(), s.landing.size()))) {
      best = &r.best_evaluated;
      best_cost = c;
    }
  }
  // A reused subtree was expanded against the previous plan's state: its
  // path may break the rules from this one. The rollouts' sequences never do.
  const bool path_ok = domain.obeys_rules(root, plan.schedule.modes, s.options);
  if (!path_ok || (settings.answer_best_evaluated && best_cost < plan.cost)) {
    plan.schedule.modes = *best;
    plan.cost = best_cost;
  }
  const detail::PlanCounters& n = domain.counters();
  plan.stats.iterations = r.iterations;
  plan.stats.rollouts = r.evaluations;
  plan.stats.mpc_solves = n.solves;
  plan.stats.cache_hits = n.cache_hits;
  plan.stats.failed_solves = n.failed_solves;
  plan.stats.stop = r.stop;
  if (settings.reuse_max_velocity_error >= 0) s.have_prediction = domain.predict_next(plan.schedule.modes, s.predicted);
  plan.stats.time = std::chrono::steady_clock::now() - start;
  s.last_plan = plan.schedule.modes;
}

double GaitPlanner::evaluate(const std::vector<ContactMode>& sequence) { return impl_->domain().evaluate(sequence, 0); }

EnumerationResult enumerate_optimum(const RobotModel& robot, const PlannerSettings& settings, const BodyState& state,
                                    const SwingClock& clock, const VelocityCommand& command,
                                    const ReferenceSettings& reference) {
  const auto start = std::chrono::steady_clock::now();
  settings.validate();
  PlannerSettings s = settings.for_robot(robot);
  s.search.threads = 1;
  s.validate();
  GaitDomain domain(robot, s);
  domain.set_situation(state, clock, reference, command, 0);
  EnumerationResult best;
  best.cost = std::numeric_limits<double>::infinity();
  std::vector<ContactMode> seq;
  std::vector<std::vector<ContactMode>> options(static_cast<std::size_t>(s.horizon));
  // Depth-first over every feasible sequence.
  auto dfs = [&](auto&& self, const GaitNode& node) -> void {
    const auto depth = seq.size();
    if (static_cast<int>(depth) == s.horizon) {
      const double j = domain.evaluate(seq, 0);
      ++best.sequences;
      if (j < best.cost) {
        best.cost = j;
        best.best = seq;
      }
      return;
    }
    auto& opts = options[depth];
    opts.clear();
    domain.actions(node, opts);
    for (std::size_t o = 0; o < opts.size(); ++o) {
      const ContactMode m = options[depth][o];
      seq.push_back(m);
      self(self, domain.apply(node, m));
      seq.pop_back();
    }
  };
  dfs(dfs, domain.root());
  best.time = std::chrono::steady_clock::now() - start;
  return best;
}

}  // namespace legged
