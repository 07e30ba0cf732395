/// @file
/// A fixed pool of worker threads that runs an indexed loop [0, count) with the
/// calling thread taking part. No allocation per job: the job is a function
/// pointer plus a context pointer.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

namespace mcts::detail {

class WorkerPool {
 public:
  // `threads` counts the calling thread: threads - 1 workers are started.
  explicit WorkerPool(std::size_t threads) {
    for (std::size_t w = 1; w < threads; ++w) workers_.emplace_back([this, w] { work(w); });
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  ~WorkerPool() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    for (auto& t : workers_) t.join();
  }

  [[nodiscard]] std::size_t threads() const noexcept { return workers_.size() + 1; }

  // Calls fn(index, worker) for every index in [0, count); worker is in
  // [0, threads()). Rethrows the first exception a call threw.
  template <class Fn>
  void run(std::size_t count, Fn& fn) {
    if (count == 0) return;
    if (workers_.empty() || count == 1) {
      for (std::size_t i = 0; i < count; ++i) fn(i, 0);
      return;
    }
    {
      std::lock_guard lock(mutex_);
      job_ = &invoke<Fn>;
      context_ = &fn;
      count_ = count;
      next_.store(0, std::memory_order_relaxed);
      pending_ = workers_.size();
      error_ = nullptr;
      ++generation_;
    }
    wake_.notify_all();
    drain(0);
    std::unique_lock lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    job_ = nullptr;
    // Handed on, not kept: the exception (and whatever it holds) dies with its handling.
    if (error_) std::rethrow_exception(std::exchange(error_, nullptr));
  }

 private:
  template <class Fn>
  static void invoke(void* context, std::size_t index, std::size_t worker) {
    (*static_cast<Fn*>(context))(index, worker);
  }

  void drain(std::size_t worker) {
    for (;;) {
      const std::size_t i = next_.fetch_add(1, std::memory_order_relaxed);
      if (i >= count_) return;
      try {
        job_(context_, i, worker);
      } catch (...) {
        std::lock_guard lock(mutex_);
        if (!error_) error_ = std::current_exception();
      }
    }
  }

  void work(std::size_t worker) {
    std::uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return stopping_ || generation_ != seen; });
        if (stopping_) return;
        seen = generation_;
      }
      drain(worker);
      {
        std::lock_guard lock(mutex_);
        if (--pending_ == 0) done_.notify_one();
      }
    }
  }

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  void (*job_)(void*, std::size_t, std::size_t) = nullptr;
  void* context_ = nullptr;
  std::size_t count_ = 0;
  std::atomic<std::size_t> next_{0};
  std::size_t pending_ = 0;
  std::uint64_t generation_ = 0;
  std::exception_ptr error_;
  bool stopping_ = false;
};

}  // namespace mcts::detail
