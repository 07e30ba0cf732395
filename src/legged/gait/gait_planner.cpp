#include "legged/gait/gait_planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace legged {

std::uint64_t pack(const ContactMode* modes, std::size_t n) {
  std::uint64_t key = n;
  for (std::size_t k = 0; k < n; ++k) key = (key << 6) | modes[k].bits();
  return key;
}

struct GaitDomain::Workers {
  std::vector<std::unique_ptr<Mpc>> mpc;
  std::vector<MpcSolution> solution;
  std::vector<std::vector<ContactMode>> sequence;
  std::vector<std::vector<ContactMode>> options;
};

namespace {
PlannerSettings checked(PlannerSettings s) {
  if (s.horizon < 1 || s.horizon > max_horizon)
    throw std::invalid_argument("PlannerSettings::horizon must be 1.." + std::to_string(max_horizon));
  if (!(s.dt > 0)) throw std::invalid_argument("PlannerSettings::dt must be > 0");
  if (!(s.min_swing_time >= 0)) throw std::invalid_argument("PlannerSettings::min_swing_time must be >= 0");
  if (!(s.contact_cost >= 0)) throw std::invalid_argument("PlannerSettings::contact_cost must be >= 0");
  if (std::isnan(s.reuse_max_velocity_error))
    throw std::invalid_argument("PlannerSettings::reuse_max_velocity_error must be a number (negative: off)");
  s.mpc.steps = s.horizon;
  s.mpc.dt = s.dt;
  s.search.validate();
  return s;
}
}  // namespace

GaitDomain::GaitDomain(const RobotModel& robot, const PlannerSettings& settings, std::shared_ptr<PlanContext> context)
    : settings_(checked(settings)),
      legs_(robot.leg_count()),
      rule_{settings_.min_swing_time},
      context_(std::move(context)),
      workers_(std::make_shared<Workers>()) {
  for (const auto& leg : robot.legs) hips_.push_back(leg.hip);
  if (settings_.max_reach > 0) {
    reach_ = settings_.max_reach;
  } else if (settings_.max_reach == 0) {
    const double l = robot.upper_length + robot.lower_length, h = robot.nominal_height - robot.foot_radius;
    reach_ = 0.8 * std::sqrt(std::max(l * l - h * h, 0.0));
  } else {
    reach_ = -1;
  }
  if (settings_.min_stance_legs > legs_)
    throw std::invalid_argument("PlannerSettings::min_stance_legs: " + std::to_string(settings_.min_stance_legs) +
                                " is more than the robot's " + std::to_string(legs_) + " legs");
  min_stance_ = settings_.min_stance_legs == 0 ? (legs_ >= 3 ? 2 : 1) : std::max(settings_.min_stance_legs, 0);
  const std::size_t n = settings_.search.threads;
  for (std::size_t w = 0; w < n; ++w) {
    workers_->mpc.push_back(std::make_unique<Mpc>(robot, settings_.mpc));
    workers_->solution.emplace_back();
    workers_->sequence.emplace_back();
    workers_->sequence.back().reserve(static_cast<std::size_t>(settings_.horizon));
    workers_->options.emplace_back();
    workers_->options.back().reserve(64);
  }
}

bool GaitDomain::reachable(const State& s, int leg) const {
  if (!(reach_ > 0)) return true;
  const auto& steps = context_->reference.steps;
  const auto k = static_cast<std::size_t>(s.depth - context_->root_depth);
  if (k + 1 >= steps.size()) return true;
  const auto i = static_cast<std::size_t>(leg);
  double fx, fy;
  if (s.clock.mode.stance(leg)) {
    fx = s.feet[i][0];
    fy = s.feet[i][1];
  } else {
    fx = steps[k].feet(0, leg);
    fy = steps[k].feet(1, leg);
  }
  const StepReference& end = steps[k + 1];
  const Vec3 hip = end.position + end.rotation * hips_[i];
  return std::hypot(fx - hip.x(), fy - hip.y()) <= reach_;
}

GaitDomain::State GaitDomain::root(const BodyState& state, const SwingClock& clock) const {
  State r;
  r.depth = context_->root_depth;
  r.clock = clock;
  for (int i = 0; i < legs_; ++i) r.feet[static_cast<std::size_t>(i)] = {state.feet(0, i), state.feet(1, i)};
  return r;
}

void GaitDomain::actions(const State& s, std::vector<Action>& out) const {
  if (s.depth >= context_->root_depth + static_cast<std::uint32_t>(settings_.horizon)) return;
  const auto first = static_cast<std::ptrdiff_t>(out.size());
  rule_.feasible(s.clock, out);  // never empty: all-swing is always allowed
  // Keep the modes that pass `ok`, unless none does (then the rule gives way).
  auto filter = [&](auto ok) {
    const auto begin = out.begin() + first;
    if (std::none_of(begin, out.end(), ok)) return;
    out.erase(std::remove_if(begin, out.end(), [&](const ContactMode& m) { return !ok(m); }), out.end());
  };
  // Support first: the most legs down that the minimum swing allows, up to
  // min_stance_legs (a rule that cannot be met is met as far as it can).
  int most = 0;
  for (auto it = out.begin() + first; it != out.end(); ++it) most = std::max(most, it->stance_count());
  const int support = std::min(min_stance_, most);
  filter([&](const ContactMode& m) { return m.stance_count() >= support; });
  if (!(reach_ > 0)) return;
  // Reach: legs that may not stand over this step.
  unsigned blocked = 0;
  for (int i = 0; i < legs_; ++i)
    if (!reachable(s, i)) blocked |= 1u << i;
  if (blocked != 0) filter([&](const ContactMode& m) { return (m.bits() & blocked) == 0; });
}

bool GaitDomain::obeys_rules(State from, const std::vector<ContactMode>& seq) const {
  std::vector<ContactMode> options;
  return obeys_rules(from, seq, options);
}

bool GaitDomain::obeys_rules(State from, const std::vector<ContactMode>& seq, std::vector<ContactMode>& options) const {
  for (const auto& m : seq) {
    options.clear();
    actions(from, options);
    if (std::find(options.begin(), options.end(), m) == options.end()) return false;
    from = apply(from, m);
  }
  return true;
}

GaitDomain::State GaitDomain::apply(const State& s, const Action& a) const {
  State n = s;
  n.sequence[s.depth % sequence_ring] = a;
  n.depth = s.depth + 1;
  n.clock = s.clock.after(a, settings_.dt);
  const auto& steps = context_->reference.steps;
  const auto k = static_cast<std::size_t>(s.depth - context_->root_depth);
  for (int i = 0; i < legs_; ++i)
    if (a.stance(i) && !s.clock.mode.stance(i) && k < steps.size())
      n.feet[static_cast<std::size_t>(i)] = {steps[k].feet(0, i), steps[k].feet(1, i)};
  return n;
}

double GaitDomain::rollout(const State& s, mcts::Rng& rng, std::size_t worker) const {
  auto& seq = workers_->sequence[worker];
  auto& options = workers_->options[worker];
  seq.clear();
  for (std::uint32_t k = context_->root_depth; k < s.depth; ++k) seq.push_back(s.sequence[k % sequence_ring]);
  State cur = s;
  while (static_cast<int>(seq.size()) < settings_.horizon) {
    options.clear();
    actions(cur, options);
    const ContactMode m = options[rng.uniform_index(options.size())];
    seq.push_back(m);
    cur = apply(cur, m);
  }
  return evaluate(seq, worker);
}

double GaitDomain::evaluate(const std::vector<ContactMode>& sequence, std::size_t worker) const {
  PlanContext& ctx = *context_;
  const std::uint64_t key = pack(sequence.data(), sequence.size());
  if (settings_.cache) {
    std::lock_guard lock(ctx.cache_mutex);
    if (const double* hit = ctx.cache.find(key)) {
      ctx.cache_hits.fetch_add(1, std::memory_order_relaxed);
      return *hit;
    }
  }
  Mpc& mpc = *workers_->mpc[worker];
  MpcSolution& sol = workers_->solution[worker];
  // Cold start (the MPC also tries the pyramid-free optimum): the value of a
  // sequence then does not depend on which worker or what solved before,
  // so caching and threads leave the search deterministic.
  mpc.solve(ctx.state, sequence, ctx.reference, {}, sol);
  ctx.solves.fetch_add(1, std::memory_order_relaxed);
  double j;
  if (sol.usable()) {
    int air = 0;
    for (const auto& m : sequence) air += legs_ - m.stance_count();
    j = sol.cost + settings_.contact_cost * air;
  } else {
    ctx.failed_solves.fetch_add(1, std::memory_order_relaxed);
    j = settings_.failed_solve_cost;
  }
  if (settings_.cache) {
    std::lock_guard lock(ctx.cache_mutex);
    ctx.cache.insert(key, j);
  }
  {
    std::lock_guard lock(ctx.best_mutex);
    if (j < ctx.best_cost || (j == ctx.best_cost && key < ctx.best_key)) {
      ctx.best_cost = j;
      ctx.best_key = key;
      ctx.best_sequence = sequence;
    }
  }
  return j;
}

bool GaitDomain::predict_next(const std::vector<ContactMode>& sequence, BodyState& next) const {
  Mpc& mpc = *workers_->mpc[0];
  MpcSolution& sol = workers_->solution[0];
  mpc.solve(context_->state, sequence, context_->reference, {}, sol);
  if (!sol.usable() || sol.states.size() < 2) return false;
  next = sol.states[1];
  return true;
}

GaitPlanner::GaitPlanner(const RobotModel& robot, PlannerSettings settings)
    : robot_(robot),
      settings_(checked(std::move(settings))),
      context_(std::make_shared<PlanContext>()),
      domain_(robot_, settings_, context_),
      search_(domain_, settings_.search) {}

Plan GaitPlanner::plan(const BodyState& state, const SwingClock& clock, const VelocityCommand& command) {
  Plan plan;
  plan_into(state, clock, command, plan);
  return plan;
}

void GaitPlanner::plan_into(const BodyState& state, const SwingClock& clock, const VelocityCommand& command,
                            Plan& plan) {
  const auto start = std::chrono::steady_clock::now();
  if (!state.finite()) throw std::invalid_argument("GaitPlanner::plan: the state is not finite");
  if (clock.mode.legs() != robot_.leg_count())
    throw std::invalid_argument("GaitPlanner::plan: the contact clock has " + std::to_string(clock.mode.legs()) +
                                " legs, the robot " + std::to_string(robot_.leg_count()));
  PlanContext& ctx = *context_;
  ctx.state = state;
  make_reference(robot_, state, command, settings_.dt, settings_.horizon, settings_.reference, ctx.reference);
  ctx.cache.clear();
  ctx.solves = 0;
  ctx.cache_hits = 0;
  ctx.failed_solves = 0;
  ctx.reset_best();

  // Tree reuse: the previous plan's first step was executed if the robot is
  // now in that contact mode.
  plan.stats = {};
  const bool as_planned = settings_.reuse_max_velocity_error < 0 ||
                          (have_prediction_ && (state.velocity - predicted_.velocity).norm() <=
                                                   settings_.reuse_max_velocity_error);
  const bool reuse = settings_.reuse_tree && as_planned && !last_plan_.empty() && clock.mode == last_plan_.front() &&
                     !search_.tree().empty() && search_.advance(last_plan_.front());
  ctx.root_depth = reuse ? ctx.root_depth + 1 : 0;
  plan.stats.reused_tree = reuse;
  const GaitNode root = domain_.root(state, clock);

  // A candidate that random rollouts almost never draw: every leg down as
  // soon as the domain's rules allow (standing still, at 0 m/s).
  landing_.clear();
  land_all(root, landing_);
  domain_.evaluate(landing_, 0);

  if (!reuse) search_.reset(root);
  search_.run_into(settings_.budget, result_);
  const mcts::Result<GaitDomain>& r = result_;

  plan.schedule.dt = settings_.dt;
  plan.schedule.modes = r.actions;  // cut short (deadline): completed by landing
  land_all(root, plan.schedule.modes);
  plan.cost = domain_.evaluate(plan.schedule.modes, 0);
  plan.stats.tree_path_cost = plan.cost;
  // A reused subtree was expanded against the previous plan's state: its
  // path may break the rules from this one. The rollouts' sequences never do.
  const bool path_ok = domain_.obeys_rules(root, plan.schedule.modes, options_);
  if (!ctx.best_sequence.empty() &&
      (!path_ok || (settings_.answer_best_evaluated && ctx.best_cost < plan.cost))) {
    plan.schedule.modes = ctx.best_sequence;
    plan.cost = ctx.best_cost;
  }
  plan.stats.iterations = r.iterations;
  plan.stats.rollouts = r.evaluations;
  plan.stats.mpc_solves = ctx.solves;
  plan.stats.cache_hits = ctx.cache_hits;
  plan.stats.failed_solves = ctx.failed_solves;
  plan.stats.stop = r.stop;
  if (settings_.reuse_max_velocity_error >= 0)
    have_prediction_ = domain_.predict_next(plan.schedule.modes, predicted_);
  plan.stats.time = std::chrono::steady_clock::now() - start;
  last_plan_ = plan.schedule.modes;
}

double GaitPlanner::evaluate(const std::vector<ContactMode>& sequence) { return domain_.evaluate(sequence, 0); }

void GaitPlanner::land_all(GaitNode node, std::vector<ContactMode>& sequence) {
  for (const auto& m : sequence) node = domain_.apply(node, m);
  std::vector<ContactMode>& options = options_;
  while (static_cast<int>(sequence.size()) < settings_.horizon) {
    // The allowed mode with the most legs down (the first of equals).
    options.clear();
    domain_.actions(node, options);
    const ContactMode m = *std::max_element(options.begin(), options.end(), [](const ContactMode& a, const ContactMode& b) {
      return a.stance_count() < b.stance_count();
    });
    sequence.push_back(m);
    node = domain_.apply(node, m);
  }
}

EnumerationResult enumerate_optimum(const RobotModel& robot, const PlannerSettings& settings, const BodyState& state,
                                    const SwingClock& clock, const VelocityCommand& command) {
  const auto start = std::chrono::steady_clock::now();
  PlannerSettings s = settings;
  s.search.threads = 1;
  auto ctx = std::make_shared<PlanContext>();
  ctx->state = state;
  GaitDomain domain(robot, s, ctx);
  make_reference(robot, state, command, domain.settings().dt, domain.settings().horizon, domain.settings().reference,
                 ctx->reference);
  EnumerationResult best;
  best.cost = std::numeric_limits<double>::infinity();
  std::vector<ContactMode> seq;
  std::vector<std::vector<ContactMode>> options(static_cast<std::size_t>(domain.settings().horizon));
  // Depth-first over every feasible sequence.
  auto dfs = [&](auto&& self, const GaitNode& node) -> void {
    const auto depth = seq.size();
    if (static_cast<int>(depth) == domain.settings().horizon) {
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
  dfs(dfs, domain.root(state, clock));
  best.time = std::chrono::steady_clock::now() - start;
  return best;
}

}  // namespace legged
