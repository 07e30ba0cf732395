// A warm search allocates nothing per iteration: global operator new is
// replaced here to count heap allocations.
#include <gtest/gtest.h>

#include <atomic>
#include <functional>
#include <cstdlib>
#include <new>

#include "domains/scheduling.hpp"
#include "mcts/test_domains.hpp"

namespace {
std::atomic<bool> counting{false};
std::atomic<std::size_t> allocations{0};
}  // namespace

// The replacements pair malloc with free; GCC cannot see that the two belong
// together once inlined, hence the pragma.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t n) {
  if (counting.load(std::memory_order_relaxed)) allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

namespace sch = examples::scheduling;

std::size_t allocations_during(const std::function<void()>& fn) {
  allocations = 0;
  counting = true;
  fn();
  counting = false;
  return allocations.load();
}

TEST(Allocation, CountingWorks) {
  EXPECT_GE(allocations_during([] {
              auto* v = new std::vector<int>(100);
              delete v;
            }),
            2u);
}

TEST(Allocation, WarmSearchAllocatesNothing) {
  for (std::size_t threads : {1u, 2u}) {
    sch::Domain d(sch::random_instance(9, 5));
    mcts::Search<sch::Domain> s(
        d,
        mcts::Options{
            .exploration = 20, .rollouts_per_node = 9, .seed = 3, .threads = threads, .normalize_exploration = false});
    const mcts::Budget budget{.max_iterations = 500, .stop_at_full_depth = false};
    mcts::Result<sch::Domain> result;
    // Warm-up: two plan-and-advance cycles grow both tree buffers (advance
    // re-packs into the spare one and swaps) to their working size.
    for (int cycle = 0; cycle < 2; ++cycle) {
      s.reset(sch::State{});
      s.run_into(budget, result);
      s.advance(result.actions.front());
    }
    ASSERT_EQ(result.iterations, 500u);
    const std::size_t n = allocations_during([&] {
      s.reset(sch::State{});
      s.run_into(budget, result);
    });
    EXPECT_EQ(n, 0u) << threads << " threads: " << n << " allocations in a warm run of 500 iterations";
    const auto first = result.actions.front();
    const std::size_t m = allocations_during([&] {
      s.advance(first);
      s.run_into(mcts::Budget{.max_iterations = 50, .stop_at_full_depth = false}, result);
    });
    EXPECT_EQ(m, 0u) << threads << " threads: advance and search on allocated " << m << " times";
  }
}

}  // namespace
