#include "legged/gait_planner.hpp"

#include <chrono>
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

void GaitDomain::actions(const State& s, std::vector<Action>& out) const {
  if (s.depth >= context_->root_depth + static_cast<std::uint32_t>(settings_.horizon)) return;
  rule_.feasible(s.clock, out);
}

GaitDomain::State GaitDomain::apply(const State& s, const Action& a) const {
  State n = s;
  n.sequence[s.depth % sequence_ring] = a;
  n.depth = s.depth + 1;
  n.clock = s.clock.after(a, settings_.dt);
  return n;
}

double GaitDomain::rollout(const State& s, mcts::Rng& rng, std::size_t worker) const {
  auto& seq = workers_->sequence[worker];
  auto& options = workers_->options[worker];
  seq.clear();
  for (std::uint32_t k = context_->root_depth; k < s.depth; ++k) seq.push_back(s.sequence[k % sequence_ring]);
  SwingClock clock = s.clock;
  while (static_cast<int>(seq.size()) < settings_.horizon) {
    options.clear();
    rule_.feasible(clock, options);
    const ContactMode m = options[rng.uniform_index(options.size())];
    seq.push_back(m);
    clock = clock.after(m, settings_.dt);
  }
  return evaluate(seq, worker);
}

double GaitDomain::evaluate(const std::vector<ContactMode>& sequence, std::size_t worker) const {
  PlanContext& ctx = *context_;
  const std::uint64_t key = pack(sequence.data(), sequence.size());
  if (settings_.cache) {
    std::lock_guard lock(ctx.cache_mutex);
    if (auto it = ctx.cache.find(key); it != ctx.cache.end()) {
      ctx.cache_hits.fetch_add(1, std::memory_order_relaxed);
      return it->second;
    }
  }
  Mpc& mpc = *workers_->mpc[worker];
  MpcSolution& sol = workers_->solution[worker];
  // Cold start (the MPC also tries the pyramid-free optimum): the value of a
  // sequence then does not depend on which worker or what solved before,
  // so caching and threads leave the search deterministic.
  mpc.solve(ctx.state, sequence, ctx.reference, nullptr, sol);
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
    ctx.cache.emplace(key, j);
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

GaitPlanner::GaitPlanner(const RobotModel& robot, PlannerSettings settings)
    : robot_(robot),
      settings_(checked(std::move(settings))),
      context_(std::make_shared<PlanContext>()),
      domain_(robot_, settings_, context_),
      search_(domain_, settings_.search) {}

Plan GaitPlanner::plan(const BodyState& state, const SwingClock& clock, const VelocityCommand& command) {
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

  // A candidate that random rollouts almost never draw: every leg down as
  // soon as the minimum-swing rule allows (standing still, at 0 m/s).
  std::vector<ContactMode> landing;
  land_all(clock, landing);
  domain_.evaluate(landing, 0);

  // Tree reuse: the previous plan's first step was executed if the robot is
  // now in that contact mode.
  Plan plan;
  mcts::Result<GaitDomain> r;
  if (settings_.reuse_tree && !last_plan_.empty() && clock.mode == last_plan_.front() && !search_.tree().empty() &&
      search_.advance(last_plan_.front())) {
    ctx.root_depth += 1;
    plan.stats.reused_tree = true;
    r = search_.run(settings_.budget);
  } else {
    ctx.root_depth = 0;
    GaitNode root;
    root.clock = clock;
    r = search_.run(root, settings_.budget);
  }

  plan.schedule.dt = settings_.dt;
  plan.schedule.modes = r.actions;  // cut short (deadline): completed by landing
  land_all(clock, plan.schedule.modes);
  plan.cost = domain_.evaluate(plan.schedule.modes, 0);
  plan.stats.tree_path_cost = plan.cost;
  if (settings_.answer_best_evaluated && !ctx.best_sequence.empty() && ctx.best_cost < plan.cost) {
    plan.schedule.modes = ctx.best_sequence;
    plan.cost = ctx.best_cost;
  }
  plan.stats.iterations = r.iterations;
  plan.stats.rollouts = r.evaluations;
  plan.stats.mpc_solves = ctx.solves;
  plan.stats.cache_hits = ctx.cache_hits;
  plan.stats.failed_solves = ctx.failed_solves;
  plan.stats.stop = r.stop;
  plan.stats.time = std::chrono::steady_clock::now() - start;
  last_plan_ = plan.schedule.modes;
  return plan;
}

double GaitPlanner::evaluate(const std::vector<ContactMode>& sequence) { return domain_.evaluate(sequence, 0); }

void GaitPlanner::land_all(const SwingClock& start, std::vector<ContactMode>& sequence) const {
  SwingClock c = start;
  for (const auto& m : sequence) c = c.after(m, settings_.dt);
  while (static_cast<int>(sequence.size()) < settings_.horizon) {
    ContactMode m = ContactMode::all_stance(robot_.leg_count());
    for (int i = 0; i < robot_.leg_count(); ++i) {
      const bool must_stay_up =
          !c.mode.stance(i) && c.air_time[static_cast<std::size_t>(i)] + 1e-9 < settings_.min_swing_time;
      if (must_stay_up) m = m.with(i, false);
    }
    sequence.push_back(m);
    c = c.after(m, settings_.dt);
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
  const MinSwingRule rule{domain.settings().min_swing_time};
  EnumerationResult best;
  best.cost = std::numeric_limits<double>::infinity();
  std::vector<ContactMode> seq;
  std::vector<std::vector<ContactMode>> options(static_cast<std::size_t>(domain.settings().horizon));
  // Depth-first over every feasible sequence.
  auto dfs = [&](auto&& self, const SwingClock& c) -> void {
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
    rule.feasible(c, opts);
    for (std::size_t o = 0; o < opts.size(); ++o) {
      const ContactMode m = options[depth][o];
      seq.push_back(m);
      self(self, c.after(m, domain.settings().dt));
      seq.pop_back();
    }
  };
  dfs(dfs, clock);
  best.time = std::chrono::steady_clock::now() - start;
  return best;
}

}  // namespace legged
