#include "schedule_buffer.hpp"

#include <cmath>
#include <utility>

#include "grid.hpp"

namespace legged::detail {

bool ScheduleBuffer::offer(ContactSchedule& schedule, double start) {
  if (schedule.modes.empty() || !(schedule.dt > 0)) return false;
  std::swap(next_, schedule);
  next_start_ = start;
  has_next_ = true;
  return true;
}

void ScheduleBuffer::adopt() {
  if (!has_next_) return;
  std::swap(current_, next_);
  current_start_ = next_start_;
  has_next_ = false;
}

ContactMode ScheduleBuffer::mode_at(double t) const {
  const bool next = has_next_ && t + eps >= next_start_;
  const ContactSchedule& s = next ? next_ : current_;
  const double start = next ? next_start_ : current_start_;
  const double k = step_covering(t, start, s.dt);
  if (k >= 0 && k < static_cast<double>(s.modes.size())) return s.modes[static_cast<std::size_t>(k)];
  return ContactMode::all_stance(legs_);
}

bool ScheduleBuffer::covers(double t) const {
  if (has_next_ && t + eps >= next_start_) return t < next_start_ + next_.duration() - eps;
  return !current_.modes.empty() && t + eps >= current_start_ && t < current_start_ + current_.duration() - eps;
}

double ScheduleBuffer::end() const {
  return has_next_ ? next_start_ + next_.duration() : current_start_ + current_.duration();
}

}  // namespace legged::detail
