#include "legged/control/robot_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "legged/model/settings_error.hpp"

#ifdef __linux__
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>
#endif

namespace legged {

void ThreadPlacement::validate(const char* field) const {
  require(cpu >= -1 && cpu < 1024, field, "cpu must be -1 (anywhere) or a CPU number below 1024");
  require(priority >= 0 && priority <= 99, field, "priority must be 0 (the default scheduler) to 99 (SCHED_FIFO)");
}

bool place_this_thread(const ThreadPlacement& p) {
  bool ok = true;
#ifdef __linux__
  if (p.cpu >= 0) {
    if (p.cpu < CPU_SETSIZE) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(p.cpu, &set);
      ok = pthread_setaffinity_np(pthread_self(), sizeof set, &set) == 0 && ok;
    } else {
      ok = false;
    }
  }
  if (p.priority > 0) {
    sched_param param{};
    param.sched_priority = p.priority;
    ok = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param) == 0 && ok;
  }
#else
  ok = p.cpu < 0 && p.priority <= 0;
#endif
  return ok;
}

bool lock_memory() {
#ifdef __linux__
  return mlockall(MCL_CURRENT | MCL_FUTURE) == 0;
#else
  return false;
#endif
}

double thread_cpu_time() noexcept {
#ifdef __linux__
  timespec ts{};
  if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) == 0)
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
#endif
  return std::numeric_limits<double>::quiet_NaN();
}

void LatencyHistogram::add(double seconds) noexcept {
  const double us = std::isfinite(seconds) ? std::max(seconds, 0.0) * 1e6 : 1e300;
  const auto bin = static_cast<std::size_t>(std::min(us, static_cast<double>(bins - 1)));
  ++counts_[bin];
  ++count_;
  max_ = std::max(max_, std::isfinite(seconds) ? seconds : max_);
}

std::uint64_t LatencyHistogram::count_at_least(double seconds) const noexcept {
  const double us = std::isfinite(seconds) ? std::max(seconds, 0.0) * 1e6 : static_cast<double>(bins - 1);
  std::uint64_t n = 0;
  for (auto b = static_cast<std::size_t>(std::min(us, static_cast<double>(bins - 1))); b < counts_.size(); ++b)
    n += counts_[b];
  return n;
}

double LatencyHistogram::quantile(double q) const noexcept {
  if (count_ == 0) return 0;
  const auto rank = static_cast<std::uint64_t>(std::ceil(std::clamp(q, 0.0, 1.0) * static_cast<double>(count_)));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < counts_.size(); ++b) {
    seen += counts_[b];
    if (seen < std::max<std::uint64_t>(rank, 1)) continue;
    // The bin's upper edge, never past the maximum; the last bin has no edge.
    return b + 1 == counts_.size() ? max_ : std::min(static_cast<double>(b + 1) * 1e-6, max_);
  }
  return max_;
}

void RobotLoopSettings::validate() const {
  require(std::isfinite(rate) && rate >= 0 && rate <= 100'000, "RobotLoopSettings::rate",
          "must be a number of ticks a second in [0, 100000] (0: no pacing)");
  loop.validate("RobotLoopSettings::loop");
  require(std::isfinite(spin) && spin >= 0 && spin <= 0.01, "RobotLoopSettings::spin",
          "must be a number of seconds in [0, 0.01]");
}

RobotLoop::RobotLoop(const RobotLoopSettings& settings) : settings_((settings.validate(), settings)) {
  if (settings_.rate > 0)
    period_ = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / settings_.rate));
}

void RobotLoop::begin() {
  stats_ = LoopStats{};
  if (settings_.loop.cpu >= 0 || settings_.loop.priority > 0) stats_.placed = place_this_thread(settings_.loop);
  if (settings_.lock_memory) stats_.memory_locked = lock_memory();
  start_ = std::chrono::steady_clock::now();
}

void RobotLoop::wait_for(std::uint64_t k) {
  if (settings_.rate <= 0) return;
  const auto due = start_ + static_cast<std::chrono::steady_clock::rep>(k) * period_;
  const auto now = std::chrono::steady_clock::now();
  if (now > due + period_) ++stats_.overruns;
  const auto spin =
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(settings_.spin));
  auto t = std::chrono::steady_clock::now();
  if (settings_.probe) {
    // The probe: spin all the way, timing each pass of a loop that does
    // nothing else.
    const auto from = t;
    constexpr auto threshold = std::chrono::microseconds(1);
    while (t < due) {
      const auto before = t;
      t = std::chrono::steady_clock::now();
      if (t - before >= threshold) stats_.probe_gaps.add(std::chrono::duration<double>(t - before).count());
    }
    stats_.probe_time += std::chrono::duration<double>(t - from).count();
  } else {
    // Sleep most of the way, spin the last part.
    if (due - now > spin + std::chrono::microseconds(100)) std::this_thread::sleep_until(due - spin);
    t = std::chrono::steady_clock::now();
    while (t < due) t = std::chrono::steady_clock::now();
  }
  stats_.lateness.add(std::chrono::duration<double>(t - due).count());
}

}  // namespace legged
