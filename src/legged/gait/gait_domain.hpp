// The gait planner's mcts::Domain (private): contact sequences on the tree
// grid, the minimum-swing, support and reach rules as the feasible actions,
// every rollout a random feasible completion solved with the MPC.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <vector>

#include <mcts/rng.hpp>

#include "legged/gait/gait_planner.hpp"
#include "legged/mpc/mpc.hpp"

namespace legged::detail {

// GaitNode keeps its sequence in a ring this long, so that tree reuse can
// move the root forward without re-basing the stored states.
inline constexpr int sequence_ring = 16;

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

// Pack a sequence (<= 10 modes of <= 6 legs) into a key.
std::uint64_t pack(const ContactMode* modes, std::size_t n);

// The per-plan cache: packed full sequence -> J, open addressing with linear
// probing. clear() is O(1) (a new generation); the table grows (doubles)
// only when it is half full, so once it has grown to a plan's size, plans
// allocate nothing for it. Not thread-safe on its own (the domain guards it).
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

// Counters of one plan (rollouts run on several threads).
struct PlanCounters {
  std::atomic<std::uint64_t> solves{0}, cache_hits{0}, failed_solves{0};
  void reset() {
    solves = 0;
    cache_hits = 0;
    failed_solves = 0;
  }
};

class GaitDomain {
 public:
  using State = GaitNode;
  using Action = ContactMode;

  // `settings` validated by the caller.
  GaitDomain(const RobotModel& robot, const PlannerSettings& settings);
  ~GaitDomain();
  GaitDomain(GaitDomain&&) noexcept;
  GaitDomain& operator=(GaitDomain&&) noexcept;

  // What a plan solves against: the measured state, its reference, the
  // depth of the search's root (grows with tree reuse). Between searches.
  void set_situation(const BodyState& state, const SwingClock& clock, const ReferenceSettings& reference,
                     const VelocityCommand& command, std::uint32_t root_depth);
  [[nodiscard]] std::uint32_t root_depth() const noexcept { return root_depth_; }
  [[nodiscard]] const Reference& reference() const noexcept { return reference_; }
  [[nodiscard]] PlanCounters& counters() const noexcept { return *counters_; }

  void actions(const State& s, std::vector<Action>& out) const;
  [[nodiscard]] State apply(const State& s, const Action& a) const;
  // One random feasible completion (its modes appended to `completion`),
  // solved with the MPC: J of the paper.
  double rollout(const State& s, mcts::Rng& rng, std::size_t worker, std::vector<Action>& completion) const;

  // J = sum_k J~_k + R_c (N_leg - stance legs) of a full sequence (cached).
  double evaluate(const std::vector<ContactMode>& sequence, std::size_t worker) const;
  [[nodiscard]] const PlannerSettings& settings() const noexcept { return settings_; }
  [[nodiscard]] int legs() const noexcept { return legs_; }
  // Whether `seq` (from the node `from`) obeys the domain's rules step by
  // step (`scratch`: room for the options of a step).
  [[nodiscard]] bool obeys_rules(State from, const std::vector<ContactMode>& seq,
                                 std::vector<ContactMode>& scratch) const;
  // Whether leg `leg` may be in stance over the next step of `s` (landing
  // now if it is in the air).
  [[nodiscard]] bool reachable(const State& s, int leg) const;
  // The root of the plan: the measured state's feet and contact clock.
  [[nodiscard]] const State& root() const noexcept { return root_; }
  // Leg-steps of `sequence` (a full sequence from the root) that keep a
  // stance foot beyond the reach (the rule gave way to the support rule).
  [[nodiscard]] int overreach(const std::vector<ContactMode>& sequence) const;
  // The MPC's predicted state one tree step (dt) after the plan's state, for
  // `sequence` (solved with worker 0's MPC). False when that solve failed.
  bool predict_next(const std::vector<ContactMode>& sequence, BodyState& next) const;
  // Extend `sequence` (from `start`) to the horizon, every leg landing as
  // soon as the rules allow (`scratch`: room for a step's options).
  void land_all(State start, std::vector<ContactMode>& sequence, std::vector<ContactMode>& scratch) const;

 private:
  struct Workers;  // one Mpc (and scratch) per search thread
  RobotModel robot_;
  PlannerSettings settings_;
  int legs_;
  double reach_ = 0;
  int min_stance_ = 0;
  bool batch_ = false;  // expansions open a few children at a time: list the likeliest first
  std::vector<Vec3> hips_;
  MinSwingRule rule_;
  BodyState state_;
  Reference reference_;
  std::uint32_t root_depth_ = 0;
  State root_;
  // Full sequence (packed) -> J. Guarded: rollouts run on several threads.
  std::unique_ptr<std::mutex> cache_mutex_;
  std::unique_ptr<SequenceCache> cache_;
  std::unique_ptr<PlanCounters> counters_;
  std::unique_ptr<Workers> workers_;
};

}  // namespace legged::detail
