// Umbrella header of the generic search: #include <mcts/mcts.hpp>.
#pragma once

#include "mcts/domain.hpp"
#include "mcts/graphviz.hpp"
#include "mcts/options.hpp"
#include "mcts/policies.hpp"
#include "mcts/rng.hpp"
#include "mcts/search.hpp"
#include "mcts/tree.hpp"
#include "mcts/version.hpp"
