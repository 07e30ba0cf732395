// Orders jobs on one machine to minimise total weighted tardiness with the
// paper's default policies (LCB selection, expand all, averaged random
// rollouts, mean backup) and compares with the brute-force optimum.
#include <iostream>

#include <mcts/mcts.hpp>

#include "options/parser.hpp"
#include "domains/scheduling.hpp"

namespace sch = examples::scheduling;

int main(int argc, char** argv) {
  std::size_t n = 8, rollouts = 9, threads = 1;
  std::uint64_t instance = 1, seed = 7, iterations = 3000;
  double exploration = mcts::Options{}.exploration;
  bool raw = false;
  options::Parser cli("scheduling", "scheduling: MCTS orders jobs to minimise weighted tardiness");
  cli.add(options::value("jobs", n, "number of jobs (1..10 to keep brute force quick)"));
  cli.add(options::value("instance", instance, "seed of the random instance"));
  cli.add(options::value("seed", seed, "search seed"));
  cli.add(options::value("iterations", iterations, "MCTS iteration budget"));
  cli.add(options::value("exploration", exploration,
                         "LCB exploration constant c, in units of the spread of the costs seen (with --raw: in cost "
                         "units)"));
  cli.add(options::flag("raw", raw, "the paper's raw LCB: c in cost units, no scaling"));
  cli.add(options::value("rollouts", rollouts, "random completions per new node"));
  cli.add(options::value("threads", threads, "rollout threads"));
  if (const auto exit_code = cli.parse(argc, argv)) return *exit_code;
  if (n < 1 || n > 10) {
    std::cerr << "scheduling: --jobs must be in 1..10 (got " << n << ")\n";
    return 2;
  }
  try {
    sch::Domain domain(sch::random_instance(n, instance));
    mcts::Search<sch::Domain> search(domain, mcts::Options{.exploration = exploration,
                                                           .rollouts_per_node = rollouts,
                                                           .seed = seed,
                                                           .threads = threads,
                                                           .normalize_exploration = !raw});
    const auto r = search.run(sch::State{}, mcts::Budget{.max_iterations = iterations});
    std::cout << "order:";
    for (int j : r.actions) std::cout << ' ' << j;
    std::cout << "\nbest evaluated order:";
    for (int j : r.best_evaluated) std::cout << ' ' << j;
    std::cout << "\nmcts cost " << domain.cost_of(r.actions) << "  best evaluated " << r.best_evaluated_value
              << "  optimum " << domain.brute_force_optimum() << "  iterations " << r.iterations << "  rollouts "
              << r.evaluations << "  stop " << mcts::to_string(r.stop) << "  time " << r.elapsed.count() / 1e6
              << " ms\n";
  } catch (const std::exception& e) {
    std::cerr << "scheduling: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
