/// @file
/// The Domain concept: what a planning problem must provide for mcts::Search.
///
/// A Domain is any type with
/// @code
///   using State  = ...;   // copyable
///   using Action = ...;   // copyable, equality-comparable
///   void   actions(const State&, std::vector<Action>& out) const;  // append the feasible actions; none => terminal
///   State  apply(const State&, const Action&) const;                // the successor state
///   double rollout(const State&, mcts::Rng&) const;                 // value of one random completion from State
/// @endcode
/// Optionally `double rollout(const State&, mcts::Rng&, std::size_t worker) const`
/// is used instead when present: `worker` (0 .. threads-1) lets a domain keep one
/// scratch workspace per search thread without locking. And optionally
/// @code
///   double rollout(const State&, mcts::Rng&, std::size_t worker, std::vector<Action>& completion) const;
/// @endcode
/// which also appends to `completion` the actions it took from State to the
/// end: the search then knows every full sequence it evaluated and keeps the
/// best one (Result::best_evaluated), which for a deterministic domain is a
/// real, exactly valued answer (see mcts/search.hpp).
///
/// All three members are called concurrently from several threads when
/// Options::threads > 1 (rollout only), so rollout must not mutate shared state.
///
/// The requirements are split into named concepts so that a compiler error for a
/// domain that misses a member names the member (e.g. mcts::DomainHasRollout).
#pragma once

#include <concepts>
#include <cstddef>
#include <vector>

#include "mcts/rng.hpp"

namespace mcts {

/// `D::State` and `D::Action` exist and are copyable, and actions are equality-comparable.
template <class D>
concept DomainHasStateAndAction = requires {
  typename D::State;
  typename D::Action;
}
&&std::copyable<typename D::State>&& std::copyable<typename D::Action>&& std::equality_comparable<typename D::Action>;

/// `d.actions(state, out)` exists: it appends the feasible actions of `state` to `out`.
template <class D>
concept DomainHasActions = requires(const D& d, const typename D::State& s, std::vector<typename D::Action>& out) {
  {d.actions(s, out)};
};

/// `d.apply(state, action)` exists and returns the successor state.
template <class D>
concept DomainHasApply = requires(const D& d, const typename D::State& s, const typename D::Action& a) {
  { d.apply(s, a) } -> std::convertible_to<typename D::State>;
};

/// The rollout that reports the actions it took (optional).
template <class D>
concept DomainRecordsRollouts = requires(const D& d, const typename D::State& s, Rng& rng, std::size_t worker,
                                         std::vector<typename D::Action>& completion) {
  { d.rollout(s, rng, worker, completion) } -> std::convertible_to<double>;
};

/// One of the three rollouts exists: `rollout(state, rng)`, `rollout(state, rng, worker)` or the recording one
/// (DomainRecordsRollouts).
template <class D>
concept DomainHasRollout = requires(const D& d, const typename D::State& s, Rng& rng) {
  { d.rollout(s, rng) } -> std::convertible_to<double>;
}
|| requires(const D& d, const typename D::State& s, Rng& rng, std::size_t worker) {
  { d.rollout(s, rng, worker) } -> std::convertible_to<double>;
}
|| DomainRecordsRollouts<D>;

/// A planning problem mcts::Search can run on: the members listed in domain.hpp, all present.
template <class D>
concept Domain = DomainHasStateAndAction<D> && DomainHasActions<D> && DomainHasApply<D> && DomainHasRollout<D>;

/// Calls the worker-aware rollout when the domain has one (a recording-only
/// domain records into a per-thread scratch that is thrown away).
template <Domain D>
double call_rollout(const D& domain, const typename D::State& state, Rng& rng, std::size_t worker) {
  if constexpr (requires { domain.rollout(state, rng, worker); }) {
    return static_cast<double>(domain.rollout(state, rng, worker));
  } else if constexpr (requires { domain.rollout(state, rng); }) {
    return static_cast<double>(domain.rollout(state, rng));
  } else {
    thread_local std::vector<typename D::Action> completion;
    completion.clear();
    return static_cast<double>(domain.rollout(state, rng, worker, completion));
  }
}

/// Calls the recording rollout: `completion` is cleared, then filled.
template <Domain D>
requires DomainRecordsRollouts<D>
double call_recording_rollout(const D& domain, const typename D::State& state, Rng& rng, std::size_t worker,
                              std::vector<typename D::Action>& completion) {
  completion.clear();
  return static_cast<double>(domain.rollout(state, rng, worker, completion));
}

}  // namespace mcts
