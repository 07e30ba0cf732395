#include "gait_domain.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace legged::detail {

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

GaitDomain::GaitDomain(const RobotModel& robot, const PlannerSettings& settings)
    : robot_(robot),
      settings_(settings),
      legs_(robot.leg_count()),
      rule_{settings.min_swing_time},
      cache_mutex_(std::make_unique<std::mutex>()),
      cache_(std::make_unique<SequenceCache>()),
      counters_(std::make_unique<PlanCounters>()),
      workers_(std::make_unique<Workers>()) {
  for (const auto& leg : robot.legs) hips_.push_back(leg.hip);
  if (settings_.max_reach > 0) {
    reach_ = settings_.max_reach;
  } else if (settings_.max_reach == 0) {
    reach_ = robot.reach_limit();
  } else {
    reach_ = -1;
  }
  batch_ = settings_.expansion_children(robot) > 0;
  min_stance_ = settings_.min_stance_legs == 0 ? (legs_ >= 3 ? 2 : 1) : std::max(settings_.min_stance_legs, 0);
  const std::size_t n = settings_.search.threads;
  const MpcSettings mpc = settings_.mpc_settings();
  for (std::size_t w = 0; w < n; ++w) {
    workers_->mpc.push_back(std::make_unique<Mpc>(robot, mpc));
    workers_->solution.emplace_back();
    workers_->sequence.emplace_back();
    workers_->sequence.back().reserve(static_cast<std::size_t>(settings_.horizon));
    workers_->options.emplace_back();
    workers_->options.back().reserve(64);
  }
}

GaitDomain::~GaitDomain() = default;
GaitDomain::GaitDomain(GaitDomain&&) noexcept = default;
GaitDomain& GaitDomain::operator=(GaitDomain&&) noexcept = default;

void GaitDomain::set_situation(const BodyState& state, const SwingClock& clock, const ReferenceSettings& reference,
                               const VelocityCommand& command, std::uint32_t root_depth) {
  state_ = state;
  make_reference(robot_, state, command, settings_.dt, settings_.horizon, reference, reference_);
  root_depth_ = root_depth;
  root_ = State{};
  root_.depth = root_depth_;
  root_.clock = clock;
  for (int i = 0; i < legs_; ++i) root_.feet[static_cast<std::size_t>(i)] = {state.feet(0, i), state.feet(1, i)};
  cache_->clear();
  counters_->reset();
}

bool GaitDomain::reachable(const State& s, int leg) const {
  if (!(reach_ > 0)) return true;
  const auto& steps = reference_.steps;
  const auto k = static_cast<std::size_t>(s.depth - root_depth_);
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

int GaitDomain::overreach(const std::vector<ContactMode>& sequence) const {
  if (!(reach_ > 0)) return 0;
  int n = 0;
  State cur = root_;
  for (const ContactMode& m : sequence) {
    for (int i = 0; i < legs_; ++i)
      if (m.stance(i) && !reachable(cur, i)) ++n;
    cur = apply(cur, m);
  }
  return n;
}

void GaitDomain::actions(const State& s, std::vector<Action>& out) const {
  if (s.depth >= root_depth_ + static_cast<std::uint32_t>(settings_.horizon)) return;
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
  if (reach_ > 0) {
    // Reach: legs that may not stand over this step.
    unsigned blocked = 0;
    for (int i = 0; i < legs_; ++i)
      if (!reachable(s, i)) blocked |= 1u << i;
    if (blocked != 0) filter([&](const ContactMode& m) { return (m.bits() & blocked) == 0; });
  }
  if (batch_) {
    // Likeliest first, for an expansion that opens a few children at a time:
    // the fewest legs changed from the mode now, then the most legs down.
    const unsigned now = s.clock.mode.bits();
    std::stable_sort(out.begin() + first, out.end(), [now](const ContactMode& a, const ContactMode& b) {
      const int ca = std::popcount(a.bits() ^ now), cb = std::popcount(b.bits() ^ now);
      return ca != cb ? ca < cb : a.stance_count() > b.stance_count();
    });
  }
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
  const auto& steps = reference_.steps;
  const auto k = static_cast<std::size_t>(s.depth - root_depth_);
  for (int i = 0; i < legs_; ++i)
    if (a.stance(i) && !s.clock.mode.stance(i) && k < steps.size())
      n.feet[static_cast<std::size_t>(i)] = {steps[k].feet(0, i), steps[k].feet(1, i)};
  return n;
}

double GaitDomain::rollout(const State& s, mcts::Rng& rng, std::size_t worker, std::vector<Action>& completion) const {
  auto& seq = workers_->sequence[worker];
  auto& options = workers_->options[worker];
  seq.clear();
  for (std::uint32_t k = root_depth_; k < s.depth; ++k) seq.push_back(s.sequence[k % sequence_ring]);
  State cur = s;
  while (static_cast<int>(seq.size()) < settings_.horizon) {
    options.clear();
    actions(cur, options);
    const ContactMode m = options[rng.uniform_index(options.size())];
    seq.push_back(m);
    completion.push_back(m);
    cur = apply(cur, m);
  }
  return evaluate(seq, worker);
}

double GaitDomain::evaluate(const std::vector<ContactMode>& sequence, std::size_t worker) const {
  PlanCounters& counters = *counters_;
  const std::uint64_t key = pack(sequence.data(), sequence.size());
  if (settings_.cache) {
    std::lock_guard lock(*cache_mutex_);
    if (const double* hit = cache_->find(key)) {
      counters.cache_hits.fetch_add(1, std::memory_order_relaxed);
      return *hit;
    }
  }
  Mpc& mpc = *workers_->mpc[worker];
  MpcSolution& sol = workers_->solution[worker];
  // No warm start (the QP needs none): the value of a sequence then does
  // not depend on which worker or what solved before, so caching and
  // threads leave the search deterministic. The cost alone: the search
  // needs no states.
  mpc.solve_cost(state_, sequence, reference_, {}, sol);
  counters.solves.fetch_add(1, std::memory_order_relaxed);
  double j;
  if (sol.usable()) {
    int air = 0;
    for (const auto& m : sequence) air += legs_ - m.stance_count();
    j = sol.cost + settings_.contact_cost * air;
    if (settings_.reach_cost > 0) j += settings_.reach_cost * overreach(sequence);
  } else {
    counters.failed_solves.fetch_add(1, std::memory_order_relaxed);
    j = settings_.failed_solve_cost;
  }
  if (settings_.cache) {
    std::lock_guard lock(*cache_mutex_);
    cache_->insert(key, j);
  }
  return j;
}

bool GaitDomain::predict_next(const std::vector<ContactMode>& sequence, BodyState& next) const {
  Mpc& mpc = *workers_->mpc[0];
  MpcSolution& sol = workers_->solution[0];
  mpc.solve(state_, sequence, reference_, {}, sol);
  if (!sol.usable() || sol.states.size() < 2) return false;
  next = sol.states[1];
  return true;
}

void GaitDomain::land_all(State node, std::vector<ContactMode>& sequence, std::vector<ContactMode>& options) const {
  for (const auto& m : sequence) node = apply(node, m);
  while (static_cast<int>(sequence.size()) < settings_.horizon) {
    // The allowed mode with the most legs down (the first of equals).
    options.clear();
    actions(node, options);
    const ContactMode m = *std::max_element(
        options.begin(), options.end(),
        [](const ContactMode& a, const ContactMode& b) { return a.stance_count() < b.stance_count(); });
    sequence.push_back(m);
    node = apply(node, m);
  }
}

}  // namespace legged::detail
