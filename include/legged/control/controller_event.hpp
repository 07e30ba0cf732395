/// @file
/// What the controller fell back to in a tick (ControllerStatus::event): a
/// plain value with no heap behind it, so that a tick that falls back
/// allocates nothing; text() writes the sentence for a log.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "legged/mpc/mpc_solution.hpp"

namespace legged {

/// A fallback the controller took, or a state it left.
enum class FallbackEvent : std::uint8_t {
  none,                    ///< nothing happened this tick
  measurement_not_finite,  ///< a NaN or infinite measurement: zero torques this tick
  mpc_bridged,             ///< a failed MPC solve bridged with the last good solution
  safe_stance_entered,     ///< the safe stance began (ControllerSettings::safe_stance_time)
  balancing_without_mpc,   ///< a solve failed again during the safe stance: the balance law holds the body
  safe_stance_left,        ///< the safe stance ended; the next plan is followed again
  plan_failed,             ///< a plan failed: the rest of the last plan is followed
};

/// Why a fallback was taken.
enum class EventCause : std::uint8_t {
  none,         ///< no cause (FallbackEvent::none, measurement_not_finite, safe_stance_left)
  mpc_failed,   ///< the MPC solver returned a status that is not usable (ControllerEvent::mpc_status)
  mpc_threw,    ///< the MPC job threw (ControllerEvent::detail() is its message)
  no_solution,  ///< no MPC solution covers the present instant (every one was late, or none came)
  plan_error,   ///< the gait source failed (ControllerEvent::detail() is its error)
  plan_empty,   ///< the gait source answered with an empty schedule
};

/// "measurement_not_finite", "mpc_bridged", ...
const char* to_string(FallbackEvent e);

/// A fallback event with its cause; the solver's or the source's message is
/// copied into a fixed buffer (cut at detail_capacity characters).
struct ControllerEvent {
  static constexpr std::size_t detail_capacity = 255;  ///< characters of detail() kept

  FallbackEvent kind = FallbackEvent::none;         ///< what happened
  EventCause cause = EventCause::none;              ///< why
  MpcStatus mpc_status = MpcStatus::invalid_input;  ///< the solve's status, with EventCause::mpc_failed
  double safe_stance_time = 0;                      ///< s, with FallbackEvent::safe_stance_entered

  /// True when something happened.
  explicit operator bool() const noexcept { return kind != FallbackEvent::none; }
  /// The solver's message, the job's exception text or the source's error.
  [[nodiscard]] std::string_view detail() const noexcept { return {detail_.data(), detail_size_}; }
  /// Copies `text` (at most detail_capacity characters) into the event.
  void set_detail(std::string_view text) noexcept;
  /// Back to "nothing happened".
  void clear() noexcept;
  /// One sentence for a person, e.g. "MPC solver_failed (...): using the last good
  /// solution". Allocates: for logs, not for the tick.
  [[nodiscard]] std::string text() const;

 private:
  std::array<char, detail_capacity> detail_{};
  std::size_t detail_size_ = 0;
};

}  // namespace legged
