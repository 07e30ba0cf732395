// Orders jobs on one machine to minimise total weighted tardiness with the
// paper's default policies (LCB selection, expand all, averaged random
// rollouts, mean backup) and compares with the brute-force optimum.
#include <boost/program_options.hpp>
#include <iostream>

#include <mcts/mcts.hpp>

#include "cli.hpp"

#include "domains/scheduling.hpp"

namespace po = boost::program_options;
namespace sch = examples::scheduling;

int main(int argc, char** argv) {
  po::options_description desc("scheduling: MCTS orders jobs to minimise weighted tardiness\nOptions");
  desc.add_options()("help,h", "show this help")("jobs", po::value<std::size_t>()->default_value(8),
                                                 "number of jobs (1..10 to keep brute force quick)")(
      "instance", po::value<std::uint64_t>()->default_value(1), "seed of the random instance")(
      "seed", po::value<std::uint64_t>()->default_value(7), "search seed")(
      "iterations", po::value<std::uint64_t>()->default_value(3000), "MCTS iteration budget")(
      "exploration", po::value<double>()->default_value(mcts::Options{}.exploration),
      "LCB exploration constant c, in units of the spread of the costs seen (with --raw: in cost units)")(
      "raw", po::bool_switch(), "the paper's raw LCB: c in cost units, no scaling")(
      "rollouts", po::value<std::size_t>()->default_value(9), "random completions per new node")(
      "threads", po::value<std::size_t>()->default_value(1), "rollout threads");
  po::variables_map vm;
  if (const auto exit_code = examples::parse_command_line(argc, argv, desc, "scheduling", vm)) return *exit_code;
  const auto n = vm["jobs"].as<std::size_t>();
  if (n < 1 || n > 10) {
    std::cerr << "scheduling: --jobs must be in 1..10 (got " << n << ")\n";
    return 2;
  }
  try {
    sch::Domain domain(sch::random_instance(n, vm["instance"].as<std::uint64_t>()));
    mcts::Search<sch::Domain> search(domain, mcts::Options{.exploration = vm["exploration"].as<double>(),
                                                           .rollouts_per_node = vm["rollouts"].as<std::size_t>(),
                                                           .seed = vm["seed"].as<std::uint64_t>(),
                                                           .threads = vm["threads"].as<std::size_t>(),
                                                           .normalize_exploration = !vm["raw"].as<bool>()});
    const auto r = search.run(sch::State{}, mcts::Budget{.max_iterations = vm["iterations"].as<std::uint64_t>()});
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
