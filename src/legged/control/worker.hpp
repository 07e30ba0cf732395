// A job on its own thread, handed its input and giving its output through
// slots that the controller's tick never waits for (private to the
// controller). The tick posts an input only when the worker is idle and
// its last output has been taken; it takes an output only when one is
// ready; each hand-off is a copy under a mutex the tick only try-locks, and
// the worker holds that mutex only to change state, never while computing.
// Inputs and outputs are copy-assigned into kept objects: no allocation
// once their vectors have grown.
//
// The tick does not wake the worker: the worker looks for a new input every
// `poll` (a timed wait on its own core). Waking a sleeping thread from the
// tick is a futex syscall and an interrupt to the other core: measured on
// the development VM, 20-40 us of the tick (tick_bench), against a few us
// for everything else a tick does; the poll costs the job at most `poll`
// of its latency budget.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <stop_token>
#include <thread>

#ifdef __linux__
#include <pthread.h>
#include <sched.h>
#endif

namespace legged::detail {

template <class In, class Out>
class Worker {
 public:
  using Compute = std::function<void(const In&, Out&, std::stop_token)>;

  // `cpu` >= 0: pin the thread to that CPU (Linux; ignored elsewhere or if refused).
  // `priority` > 0: SCHED_FIFO at that priority (Linux, best effort).
  Worker(Compute compute, int cpu, std::chrono::microseconds poll, int priority = 0)
      : compute_(std::move(compute)), poll_(poll) {
    thread_ = std::jthread([this](std::stop_token stop) { loop(stop); });
#ifdef __linux__
    if (cpu >= 0 && cpu < CPU_SETSIZE) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      pthread_setaffinity_np(thread_.native_handle(), sizeof set, &set);
    }
    if (priority > 0) {
      sched_param param{};
      param.sched_priority = priority;
      pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &param);
    }
#else
    (void)cpu;
    (void)priority;
#endif
  }
  ~Worker() { stop(); }
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  // Tick side, never waits. False: busy (computing, or an output not taken yet).
  bool try_post(const In& in) {
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || state_ != State::idle) return false;
    in_ = in;
    state_ = State::posted;
    return true;
  }
  // Tick side, never waits. True: an output was ready and is now in `out`.
  bool try_take(Out& out) {
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || state_ != State::done) return false;
    out = out_;
    state_ = State::idle;
    return true;
  }
  // Asks the computation in progress to stop (its stop_token) and joins.
  void stop() {
    if (!thread_.joinable()) return;
    thread_.request_stop();
    wake_.notify_all();
    thread_.join();
  }

 private:
  enum class State { idle, posted, computing, done };

  void loop(std::stop_token stop) {
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        while (state_ != State::posted) {
          if (stop.stop_requested()) return;
          wake_.wait_for(lock, stop, poll_, [] { return false; });  // woken by the timeout, or a stop
        }
        state_ = State::computing;
      }
      // in_ and out_ are the worker's alone while computing.
      compute_(in_, out_, stop);
      std::lock_guard lock(mutex_);
      state_ = State::done;
    }
  }

  Compute compute_;
  std::chrono::microseconds poll_;
  std::mutex mutex_;
  std::condition_variable_any wake_;
  State state_ = State::idle;
  In in_;
  Out out_;
  std::jthread thread_;  // last: started after, and joined before, the members it uses go
};

}  // namespace legged::detail
