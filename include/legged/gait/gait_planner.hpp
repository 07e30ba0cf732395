// The MCTS gait planner: legged::GaitDomain (an mcts::Domain over contact
// sequences on the tree grid) and legged::GaitPlanner (mcts::Search on it,
// with the paper's Table I defaults), plus the exhaustive-enumeration
// baseline that gives the true discrete optimum on short horizons.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <vector>

#include <mcts/mcts.hpp>

#include "legged/model/contact.hpp"
#include "legged/mpc/mpc.hpp"
#include "legged/mpc/reference.hpp"
#include "legged/model/robot_model.hpp"
#include "legged/model/state.hpp"

namespace legged {

inline constexpr int max_horizon = 10;
// GaitNode keeps its sequence in a ring this long, so that tree reuse can
// move the root forward without re-basing the stored states.
inline constexpr int sequence_ring = 16;

struct PlannerSettings {
  int horizon = 6;                 // tree steps (paper: 6)
  double dt = 0.1;                 // s per tree step (paper: 0.1)
  double min_swing_time = 0.2;     // s (paper: 0.2)
  double contact_cost = 30.0;      // R_c, per leg in the air per step (the paper gives no value; ours, see docs/design-notes.md)
  MpcSettings mpc = MpcSettings::rollout();  // steps and dt are set from horizon and dt
  ReferenceSettings reference;
  // c = 1.5 and n_sim = 9 as Table I; c scales with the spread of the costs
  // seen (mcts::Options::normalize_exploration): the paper's raw c = 1.5
  // against costs of hundreds is greedy (measured: at 0 m/s it never found
  // standing still, J 213 instead of 0).
  mcts::Options search{.exploration = 1.5, .rollouts_per_node = 9, .seed = 0, .threads = 1, .normalize_exploration = true};
  // 20 expansions: on plan_bench's 50 cases at the paper's horizon (6) the
  // same plans as 50 (mean cost ratio 0.99994, none worse) with 384 MPC
  // solves a plan instead of 623; in the closed loop at 0.5 m/s, where the
  // tree is widest, 80-90 ms a plan instead of 160-240 (docs/design-notes.md).
  mcts::Budget budget{.max_iterations = 20, .stop_at_full_depth = true};
  bool cache = true;               // remember the cost of every full sequence solved in a plan
  // Keep the subtree under the step just executed for the next plan (its
  // statistics, from the previous state, act as a prior), when the measured
  // contact mode is the one that plan's first step commanded.
  bool reuse_tree = true;
  // Reuse only while the robot moves as planned: when >= 0, the tree is
  // dropped if the measured CoM velocity differs by more than this (m/s)
  // from the one the last plan's MPC predicted for now (a push, a slip).
  // Negative: off (reuse whenever the contact mode matches). Measured at
  // 1.5 m/s under three 50 N pushes: reuse 32 of 60 runs fell, a fresh tree
  // every plan 7 of 60 (docs/results.md).
  double reuse_max_velocity_error = -1.0;
  // The plan returned: the cheapest full sequence any rollout evaluated
  // (true), or the tree's recommended path (false: the paper's answer).
  // Rollouts are deterministic MPC solves, so the cheapest one seen is a
  // real, feasible, exactly-costed sequence; the tree path's mean cost is
  // diluted by the exploration below it.
  bool answer_best_evaluated = true;
  double failed_solve_cost = 1e7;  // J of a sequence whose MPC failed (it must lose, not crash)
  // Leg reach: a stance foot must stay within this horizontal distance (m)
  // of its hip, at the end of every step (hips from the reference pose; a
  // foot that lands goes to its reference foothold). The rigid-body model
  // knows no leg workspace: without this the planner kept feet in stance
  // 0.6 m behind their hips at 1 m/s (for the contact reward), and the robot
  // fell. 0: 0.8 x the horizontal reach at the nominal height,
  // sqrt((l1 + l2)^2 - (h - r)^2) (0.26 m for examples/config/quadruped.ini);
  // negative: no reach rule (the paper's planner).
  double max_reach = 0.0;
  // Support: at least this many legs in stance at every step. 0: 2 for
  // robots of 3 or more legs, 1 for a biped; negative: no rule (the
  // paper's planner, which allows flight). The rigid-body MPC rates a body
  // on one leg as merely expensive; our whole-body controller cannot hold it
  // (measured: on one leg at 1 m/s the foot lost contact under the 250 N the
  // MPC asked for, and the robot fell within 0.2 s).
  int min_stance_legs = 0;
};

// A node of the search: the contact sequence chosen so far and the swing
// clock at its end. Step k of the sequence is sequence[k % sequence_ring];
// depth counts from the first plan's root (tree reuse moves the root on).
struct GaitNode {
  std::array<ContactMode, sequence_ring> sequence{};
  std::uint32_t depth = 0;
  SwingClock clock;
  // Where each stance foot stands (world x, y), for the reach rule.
  std::array<std::array<double, 2>, max_legs> feet{};
};

// The per-plan cache: packed full sequence -> J, open addressing with linear
// probing. clear() is O(1) (a new generation); the table grows (doubles)
// only when it is half full, so once it has grown to a plan's size, plans
// allocate nothing for it. Not thread-safe on its own (PlanContext guards it).
class SequenceCache {
 public:
  // The cost stored for `key`, or nullptr.
  [[nodiscard]] const double* find(std::uint64_t key) const noexcept {
    if (slots_.empty()) return nullptr;
    for (std::size_t i = index(key);; i = (i + 1) & mask_) {
      const Slot& s = slots_[i];
      if (s.generation != generation_) return nullptr;
      if (s.key == key) return &s.value;
    }
  }
  // Store `value` for `key` (a key already there keeps its first value).
  void insert(std::uint64_t key, double value) {
    if (2 * (size_ + 1) > slots_.size()) grow();
    for (std::size_t i = index(key);; i = (i + 1) & mask_) {
      Slot& s = slots_[i];
      if (s.generation != generation_) {
        s = {key, value, generation_};
        ++size_;
        return;
      }
      if (s.key == key) return;
    }
  }
  void clear() noexcept {
    size_ = 0;
    if (++generation_ == 0) {  // wrapped: stale stamps could match again
      for (Slot& s : slots_) s.generation = 0;
      generation_ = 1;
    }
  }
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  [[nodiscard]] std::size_t capacity() const noexcept { return slots_.size() / 2; }

 private:
  struct Slot {
    std::uint64_t key = 0;
    double value = 0;
    std::uint32_t generation = 0;
  };
  [[nodiscard]] std::size_t index(std::uint64_t key) const noexcept {
    return static_cast<std::size_t>((key * 0x9e3779b97f4a7c15ULL) >> 20) & mask_;
  }
  void grow() {
    std::vector<Slot> old;
    old.swap(slots_);
    slots_.assign(old.empty() ? 1024 : 2 * old.size(), Slot{});
    mask_ = slots_.size() - 1;
    const std::uint32_t live = generation_;
    generation_ = 1;
    size_ = 0;
    for (const Slot& s : old)
      if (s.generation == live) insert(s.key, s.value);
  }
  std::vector<Slot> slots_;
  std::size_t mask_ = 0, size_ = 0;
  std::uint32_t generation_ = 1;
};

// What one plan solves against: the measured state, its reference, and the
// per-plan cache. Shared by the domain's copies; written only between plans.
struct PlanContext {
  std::uint32_t root_depth = 0;  // depth of the search's root (grows with tree reuse)
  BodyState state;
  Reference reference;
  // Full sequence (packed) -> J. Guarded: rollouts run on several threads.
  std::mutex cache_mutex;
  SequenceCache cache;
  std::atomic<std::uint64_t> solves{0}, cache_hits{0}, failed_solves{0};
  // The cheapest full sequence evaluated (ties: the smaller key, so that the
  // answer does not depend on the order threads finish in).
  std::mutex best_mutex;
  double best_cost = 0;
  std::uint64_t best_key = 0;
  std::vector<ContactMode> best_sequence;
  void reset_best() {
    best_cost = std::numeric_limits<double>::infinity();
    best_key = std::numeric_limits<std::uint64_t>::max();
    best_sequence.clear();
  }
};

class GaitDomain {
 public:
  using State = GaitNode;
  using Action = ContactMode;

  GaitDomain(const RobotModel& robot, const PlannerSettings& settings, std::shared_ptr<PlanContext> context);

  void actions(const State& s, std::vector<Action>& out) const;
  [[nodiscard]] State apply(const State& s, const Action& a) const;
  // One random feasible completion, solved with the MPC: J of the paper.
  double rollout(const State& s, mcts::Rng& rng, std::size_t worker) const;

  // J = sum_k J~_k + R_c (N_leg - stance legs) of a full sequence (cached).
  double evaluate(const std::vector<ContactMode>& sequence, std::size_t worker) const;
  [[nodiscard]] const PlannerSettings& settings() const noexcept { return settings_; }
  [[nodiscard]] int legs() const noexcept { return legs_; }
  // The reach rule's distance (m; <= 0: off).
  [[nodiscard]] double reach() const noexcept { return reach_; }
  [[nodiscard]] int min_stance_legs() const noexcept { return min_stance_; }
  // Whether `seq` (from the node `from`) obeys the domain's rules step by step
  // (`scratch`: room for the options of a step, so that a warm call does not
  // allocate).
  [[nodiscard]] bool obeys_rules(State from, const std::vector<ContactMode>& seq) const;
  [[nodiscard]] bool obeys_rules(State from, const std::vector<ContactMode>& seq, std::vector<ContactMode>& scratch) const;
  // Whether leg `leg` may be in stance over the next step of `s` (landing
  // now if it is in the air).
  [[nodiscard]] bool reachable(const State& s, int leg) const;
  // The root of a plan from the measured state and contact clock.
  [[nodiscard]] State root(const BodyState& state, const SwingClock& clock) const;
  // The MPC's predicted state one tree step (dt) after the plan's state, for
  // `sequence` (solved with worker 0's MPC). False when that solve failed.
  bool predict_next(const std::vector<ContactMode>& sequence, BodyState& next) const;

 private:
  struct Workers;  // one Mpc (and scratch) per search thread
  PlannerSettings settings_;
  int legs_;
  double reach_ = 0;
  int min_stance_ = 0;
  std::vector<Vec3> hips_;
  MinSwingRule rule_;
  std::shared_ptr<PlanContext> context_;
  std::shared_ptr<Workers> workers_;
};

struct PlanStats {
  std::uint64_t iterations = 0;
  std::uint64_t rollouts = 0;
  std::uint64_t mpc_solves = 0;
  std::uint64_t cache_hits = 0;
  std::uint64_t failed_solves = 0;
  double tree_path_cost = 0;  // J of the tree's recommended path (the paper's answer)
  bool reused_tree = false;   // the search went on from the previous plan's subtree
  std::chrono::nanoseconds time{0};
  mcts::StopReason stop = mcts::StopReason::not_run;
};

struct Plan {
  ContactSchedule schedule;  // on the tree grid, `horizon` modes
  double cost = 0;           // J of the schedule
  PlanStats stats;
};

class GaitPlanner {
 public:
  GaitPlanner(const RobotModel& robot, PlannerSettings settings);

  // Plan from the measured state and contact clock for the command.
  Plan plan(const BodyState& state, const SwingClock& clock, const VelocityCommand& command);
  // The same into `out`, reusing its storage: once the planner's tables and
  // `out` have grown to a plan's size, a plan allocates nothing.
  void plan_into(const BodyState& state, const SwingClock& clock, const VelocityCommand& command, Plan& out);

  [[nodiscard]] const PlannerSettings& settings() const noexcept { return settings_; }
  // The cost J of any full sequence from the last plan's state (same MPC).
  double evaluate(const std::vector<ContactMode>& sequence);

 private:
  // Extend `sequence` (from `start`) to the horizon, every leg landing as
  // soon as the domain's rules allow.
  void land_all(GaitNode start, std::vector<ContactMode>& sequence);

  RobotModel robot_;
  PlannerSettings settings_;
  std::shared_ptr<PlanContext> context_;
  GaitDomain domain_;
  mcts::Search<GaitDomain> search_;
  std::vector<ContactMode> last_plan_;
  // The last plan's predicted state at the next plan (reuse_max_velocity_error).
  BodyState predicted_;
  bool have_prediction_ = false;
  // Scratch of plan_into, kept so that warm plans do not allocate.
  mcts::Result<GaitDomain> result_;
  std::vector<ContactMode> landing_, options_;
};

// The true discrete optimum: every feasible sequence of the planner's horizon
// from `clock`, each solved with the same MPC and cost. Exponential: for
// short horizons (a quadruped has up to 16^horizon sequences).
struct EnumerationResult {
  std::vector<ContactMode> best;
  double cost = 0;
  std::uint64_t sequences = 0;
  std::chrono::nanoseconds time{0};
};
EnumerationResult enumerate_optimum(const RobotModel& robot, const PlannerSettings& settings, const BodyState& state,
                                    const SwingClock& clock, const VelocityCommand& command);

// Pack a sequence (<= 10 modes of <= 6 legs) into a key.
std::uint64_t pack(const ContactMode* modes, std::size_t n);

}  // namespace legged
