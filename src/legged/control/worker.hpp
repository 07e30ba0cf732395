// A job on its own thread, handed its input and giving its output through
// slots that the controller's tick never waits for (private to the
// controller). The tick posts an input only when the worker is idle and
// its last output has been taken; it takes an output only when one is
// ready; each hand-off is a copy under a mutex the tick only try-locks, and
// the worker holds that mutex only to change state, never while computing.
// Inputs and outputs are copy-assigned into kept objects: no allocation
// once their vectors have grown.
#pragma once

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
  Worker(Compute compute, int cpu) : compute_(std::move(compute)) {
    thread_ = std::jthread([this](std::stop_token stop) { loop(stop); });
#ifdef __linux__
    if (cpu >= 0 && cpu < CPU_SETSIZE) {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(cpu, &set);
      pthread_setaffinity_np(thread_.native_handle(), sizeof set, &set);
    }
#else
    (void)cpu;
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
    lock.unlock();
    wake_.notify_one();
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
        if (!wake_.wait(lock, stop, [&] { return state_ == State::posted; })) return;  // stop requested
        state_ = State::computing;
      }
      // in_ and out_ are the worker's alone while computing.
      compute_(in_, out_, stop);
      std::lock_guard lock(mutex_);
      state_ = State::done;
    }
  }

  Compute compute_;
  std::mutex mutex_;
  std::condition_variable_any wake_;
  State state_ = State::idle;
  In in_;
  Out out_;
  std::jthread thread_;  // last: started after, and joined before, the members it uses go
};

}  // namespace legged::detail
