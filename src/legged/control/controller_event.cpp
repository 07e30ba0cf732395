#include "legged/control/controller_event.hpp"

#include <algorithm>
#include <cstdio>

namespace legged {

const char* to_string(FallbackEvent e) {
  switch (e) {
    case FallbackEvent::none:
      return "none";
    case FallbackEvent::measurement_not_finite:
      return "measurement_not_finite";
    case FallbackEvent::mpc_bridged:
      return "mpc_bridged";
    case FallbackEvent::safe_stance_entered:
      return "safe_stance_entered";
    case FallbackEvent::balancing_without_mpc:
      return "balancing_without_mpc";
    case FallbackEvent::safe_stance_left:
      return "safe_stance_left";
    case FallbackEvent::plan_failed:
      return "plan_failed";
  }
  return "unknown";
}

void ControllerEvent::set_detail(std::string_view text) noexcept {
  detail_size_ = std::min(text.size(), detail_capacity);
  std::copy_n(text.data(), detail_size_, detail_.data());
}

void ControllerEvent::clear() noexcept {
  kind = FallbackEvent::none;
  cause = EventCause::none;
  detail_size_ = 0;
}

std::string ControllerEvent::text() const {
  std::string why;
  switch (cause) {
    case EventCause::mpc_failed:
      why = std::string("MPC ") + to_string(mpc_status) + " (" + std::string(detail()) + ")";
      break;
    case EventCause::mpc_threw:
      why = "MPC job threw (" + std::string(detail()) + ")";
      break;
    case EventCause::no_solution:
      why = "no MPC solution covers now";
      break;
    case EventCause::plan_error:
      why = std::string(detail());
      break;
    case EventCause::plan_empty:
      why = "an empty schedule";
      break;
    case EventCause::none:
      break;
  }
  switch (kind) {
    case FallbackEvent::none:
      return {};
    case FallbackEvent::measurement_not_finite:
      return "measurement not finite: zero torques";
    case FallbackEvent::mpc_bridged:
      return why + ": using the last good solution";
    case FallbackEvent::safe_stance_entered: {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%g s", safe_stance_time);
      return why + "; safe stance for " + buf;
    }
    case FallbackEvent::balancing_without_mpc:
      return why + ": balancing without the MPC";
    case FallbackEvent::safe_stance_left:
      return "leaving safe stance";
    case FallbackEvent::plan_failed:
      return "plan failed (" + why + "): following the rest of the last plan";
  }
  return {};
}

}  // namespace legged
