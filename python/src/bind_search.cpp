// The generic search (mcts::Search) on a planning problem written in Python.
//
// The domain is any Python object with actions(state) -> iterable of
// actions, apply(state, action) -> state and rollout(state, rng) -> float;
// states and actions are any Python values (actions compared with ==). The
// search runs with the GIL released; every call into the domain, and every
// copy or drop of a Python value the tree holds, takes it back. So it works
// from any thread and with Options.threads > 1 (the rollouts then queue for
// the GIL: no faster, but the same answers, as the random streams depend on
// the seed and the node only). It is slow next to a C++ domain (a Python call
// per action list, successor and rollout): for prototyping a domain before
// writing it in C++. An exception the domain raises ends the run and reaches
// the caller as itself (the tree is dropped). After every call the values no
// node holds are destroyed (mcts::Search::release_unused), so a state lives
// only as long as the tree holds it; one call at a time per Search (a second
// one meanwhile, from another thread or from the domain, is a RuntimeError).
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "common.hpp"
#include "mcts/graphviz.hpp"
#include "mcts/mcts.hpp"

namespace mcts_gait_python {
namespace {

// A Python value the C++ search holds (a state or an action). Copying,
// assigning and dropping it take the GIL; moving it does not touch the
// reference count.
class PyValue {
 public:
  PyValue() = default;
  explicit PyValue(py::object o) noexcept : obj_(std::move(o)) {}  // with the GIL held
  PyValue(const PyValue& other) {
    if (!other.obj_) return;
    py::gil_scoped_acquire gil;
    obj_ = other.obj_;
  }
  PyValue(PyValue&& other) noexcept : obj_(std::move(other.obj_)) {}
  PyValue& operator=(const PyValue& other) {
    if (this != &other) {
      PyValue copy(other);
      std::swap(obj_, copy.obj_);
    }
    return *this;
  }
  PyValue& operator=(PyValue&& other) noexcept {
    PyValue taken(std::move(other));
    std::swap(obj_, taken.obj_);
    return *this;
  }
  ~PyValue() { drop(); }

  [[nodiscard]] const py::object& get() const noexcept { return obj_; }

  // Python's ==, with the GIL (an exception it raises propagates).
  friend bool operator==(const PyValue& a, const PyValue& b) {
    py::gil_scoped_acquire gil;
    return a.obj_.equal(b.obj_);
  }
  // str() of the value (the Graphviz labels).
  friend std::ostream& operator<<(std::ostream& os, const PyValue& v) {
    py::gil_scoped_acquire gil;
    return os << std::string(py::str(v.obj_));
  }

 private:
  void drop() noexcept {
    if (!obj_) return;
    py::gil_scoped_acquire gil;
    obj_ = py::object();
  }
  py::object obj_;
};

// mcts::Domain over a Python object (see the file's comment).
struct PyDomain {
  using State = PyValue;
  using Action = PyValue;

  std::shared_ptr<PyValue> domain;  // shared by the search's copies

  void actions(const State& s, std::vector<Action>& out) const {
    py::gil_scoped_acquire gil;
    if (PyErr_CheckSignals() != 0) throw py::error_already_set();  // Ctrl-C ends a long search
    const py::object listed = domain->get().attr("actions")(s.get());
    for (const py::handle a : listed) out.emplace_back(py::reinterpret_borrow<py::object>(a));
  }
  State apply(const State& s, const Action& a) const {
    py::gil_scoped_acquire gil;
    return State(domain->get().attr("apply")(s.get(), a.get()));
  }
  double rollout(const State& s, mcts::Rng& rng) const {
    const std::uint64_t seed = rng();  // the rollout's own stream, seeded from the node's
    py::gil_scoped_acquire gil;
    const py::object value = domain->get().attr("rollout")(s.get(), mcts::Rng(seed));
    try {
      return value.cast<double>();
    } catch (const py::cast_error&) {
      throw py::type_error("Search: the domain's rollout() must return a number (got " + std::string(py::repr(value)) +
                           ")");
    }
  }
};

// One search, whatever its policies (the Python class holds this).
class AnySearch {
 public:
  virtual ~AnySearch() = default;
  virtual mcts::Result<PyDomain> run(const PyValue& root, const mcts::Budget& budget) = 0;
  virtual mcts::Result<PyDomain> run(const mcts::Budget& budget) = 0;
  virtual bool advance(const PyValue& action) = 0;
  virtual void reset(const PyValue& root) = 0;
  virtual void clear() = 0;
  virtual void release_unused() = 0;
  virtual bool empty() const = 0;
  // (action, visits, mean value) of the root's created children, in tree order.
  virtual py::list root_children() const = 0;
  virtual py::object root_state() const = 0;
  virtual std::string graphviz() const = 0;
  virtual const mcts::Options& options() const = 0;
  virtual bool minimizes() const = 0;
};

template <class Select, class Backup>
class SearchOf final : public AnySearch {
 public:
  SearchOf(PyDomain domain, const mcts::Options& options, const mcts::ExpandBatch& expand)
      : search_(std::move(domain), options, Select{}, expand, mcts::RandomRollouts{}, Backup{}) {}
  mcts::Result<PyDomain> run(const PyValue& root, const mcts::Budget& budget) override {
    return search_.run(root, budget);
  }
  mcts::Result<PyDomain> run(const mcts::Budget& budget) override { return search_.run(budget); }
  bool advance(const PyValue& action) override { return search_.advance(action); }
  void reset(const PyValue& root) override { search_.reset(root); }
  void clear() override { search_.clear(); }
  void release_unused() override { search_.release_unused(); }
  bool empty() const override { return search_.tree().empty(); }
  py::list root_children() const override {
    py::list out;
    const auto& tree = search_.tree();
    if (tree.empty()) return out;
    for (const auto c : tree.children(tree.root()))
      out.append(py::make_tuple(tree.action(c).get(), tree.stats(c).visits, tree.stats(c).mean()));
    return out;
  }
  py::object root_state() const override {
    const auto& tree = search_.tree();
    if (tree.empty()) return py::none();
    return tree.state(tree.root()).get();
  }
  std::string graphviz() const override {
    std::ostringstream out;
    mcts::write_graphviz(out, search_);
    return out.str();
  }
  const mcts::Options& options() const override { return search_.options(); }
  bool minimizes() const override { return Select::minimizes; }

 private:
  mcts::Search<PyDomain, Select, mcts::ExpandBatch, mcts::RandomRollouts, Backup> search_;
};

// What Search.run answers, with Python values.
struct PySearchResult {
  py::list actions;
  double cost = 0;
  std::uint64_t iterations = 0, evaluations = 0;
  std::string stop;
  double elapsed = 0;
  std::uint32_t tree_nodes = 0;
};

PySearchResult to_python(const mcts::Result<PyDomain>& r) {
  PySearchResult out;
  for (const auto& a : r.actions) out.actions.append(a.get());
  out.cost = r.cost;
  out.iterations = r.iterations;
  out.evaluations = r.evaluations;
  out.stop = mcts::to_string(r.stop);
  out.elapsed = std::chrono::duration<double>(r.elapsed).count();
  out.tree_nodes = r.tree_nodes;
  return out;
}

// The Python Search: the domain held, the policies chosen by name.
class PySearch {
 public:
  PySearch(const py::object& domain, const mcts::Options& options, const std::string& select, const std::string& backup,
           std::size_t expand_most, bool expand_random_order) {
    if (const char* method = missing_method(domain, {"actions", "apply", "rollout"}))
      throw py::type_error(std::string("Search: the domain has no ") + method +
                           "() (it needs actions(state), apply(state, action) and rollout(state, rng))");
    PyDomain d{std::make_shared<PyValue>(py::reinterpret_borrow<py::object>(domain))};
    const mcts::ExpandBatch expand{expand_most, expand_random_order};
    const bool negamax = backup == "negamax";
    if (!negamax && backup != "mean")
      throw py::value_error("Search: backup must be 'mean' or 'negamax' (got '" + backup + "')");
    try {
      if (select == "lcb") {
        if (negamax)
          search_ = std::make_unique<SearchOf<mcts::Lcb, mcts::NegamaxBackup>>(d, options, expand);
        else
          search_ = std::make_unique<SearchOf<mcts::Lcb, mcts::MeanBackup>>(d, options, expand);
      } else if (select == "ucb1") {
        if (negamax)
          search_ = std::make_unique<SearchOf<mcts::Ucb1, mcts::NegamaxBackup>>(d, options, expand);
        else
          search_ = std::make_unique<SearchOf<mcts::Ucb1, mcts::MeanBackup>>(d, options, expand);
      } else {
        throw py::value_error("Search: select must be 'lcb' (least cost) or 'ucb1' (greatest value) (got '" + select +
                              "')");
      }
    } catch (const std::invalid_argument& e) {  // mcts::Options::validate names the field
      throw py::value_error(std::string("Search: ") + e.what());
    }
  }
  ~PySearch() { drop(); }
  PySearch(const PySearch&) = delete;
  PySearch& operator=(const PySearch&) = delete;

  PySearchResult run(const py::object& root, const mcts::Budget& budget) {
    const PyValue r(root);
    return to_python(released([&](AnySearch& s) { return s.run(r, budget); }));
  }
  PySearchResult go_on(const mcts::Budget& budget) {
    if (get().empty()) throw py::value_error("Search.go_on: no tree yet (run from a root state first)");
    return to_python(released([&](AnySearch& s) { return s.run(budget); }));
  }
  bool advance(const py::object& action) {
    if (get().empty()) throw py::value_error("Search.advance: no tree yet (run from a root state first)");
    const PyValue a(action);
    return released([&](AnySearch& s) { return s.advance(a); });
  }
  void reset(const py::object& root) {
    const PyValue r(root);
    released([&](AnySearch& s) { s.reset(r); });
  }
  void clear() {
    const BusyGuard busy(busy_, "Search");
    get().clear();
    get().release_unused();
  }
  // Reading the tree: the GIL held, the search not running.
  template <class F>
  auto read(F&& f) {
    const BusyGuard busy(busy_, "Search");
    return f(get());
  }
  AnySearch& get() const {
    if (!search_) throw std::runtime_error("Search: closed");
    return *search_;
  }
  // Drops the tree (its Python values) and the threads.
  void close() {
    if (!search_) return;
    const BusyGuard busy(busy_, "Search");
    drop();
  }

 private:
  void drop() {
    if (!search_) return;
    if (PyGILState_Check()) {
      py::gil_scoped_release release;  // worker threads join without the GIL
      search_.reset();
    } else {
      search_.reset();
    }
  }

  // f(search) with the GIL released, the search marked busy; then (the GIL
  // held) the values no node holds destroyed, also when f throws. Returns
  // what f returns.
  template <class F>
  auto released(F&& f) -> decltype(f(std::declval<AnySearch&>())) {
    const BusyGuard busy(busy_, "Search");
    AnySearch& s = get();
    struct Release {  // on the way out, the GIL taken again before it runs
      AnySearch& s;
      ~Release() { s.release_unused(); }
    } release_after{s};
    py::gil_scoped_release release;
    return f(s);
  }

  std::unique_ptr<AnySearch> search_;
  std::atomic<bool> busy_{false};
};

}  // namespace

void bind_search(py::module_& m) {
  py::class_<mcts::Rng>(
      m, "Rng",
      "The search's random generator (xoshiro256**): a rollout gets its own, seeded from the seed and "
      "the node, so a search's answers depend on its seed only.")
      .def(py::init<std::uint64_t>(), py::arg("seed") = 0x9e3779b97f4a7c15ULL, "A generator started from `seed`.")
      .def(
          "random", [](mcts::Rng& r) { return r.uniform01(); }, "A float uniform in [0, 1).")
      .def(
          "randrange",
          [](mcts::Rng& r, std::uint64_t n) {
            if (n == 0) throw py::value_error("Rng.randrange: n must be >= 1");
            return r.uniform_index(n);
          },
          py::arg("n"), "An int uniform in [0, n), without modulo bias.")
      .def(
          "choice",
          [](mcts::Rng& r, const py::sequence& s) -> py::object {
            const auto n = static_cast<std::uint64_t>(py::len(s));
            if (n == 0) throw py::index_error("Rng.choice: the sequence is empty");
            return s[static_cast<py::size_t>(r.uniform_index(n))];
          },
          py::arg("seq"), "An element of `seq`, a non-empty sequence, uniformly.")
      .def(
          "bits", [](mcts::Rng& r) { return r(); }, "The next 64 random bits, as an int.");

  py::class_<PySearchResult>(m, "SearchResult", "What Search.run answers.")
      .def_readonly("actions", &PySearchResult::actions, "the recommended path from the root (a list of actions)")
      .def_readonly("cost", &PySearchResult::cost,
                    "the mean value of the deepest node on that path: a cost with 'lcb'; with 'ucb1' a value, and "
                    "with 'negamax' the value for the player who moved into that node (its sign alternates with "
                    "the path's length)")
      .def_readonly("iterations", &PySearchResult::iterations, "expansions in this run")
      .def_readonly("evaluations", &PySearchResult::evaluations, "rollouts in this run")
      .def_readonly("stop", &PySearchResult::stop,
                    "which rule ended the run: 'iterations', 'evaluations', 'time_limit', 'full_depth', 'converged', "
                    "'node_limit', 'root_terminal' or 'cancelled'")
      .def_readonly("elapsed", &PySearchResult::elapsed, "s, wall-clock time of the run")
      .def_readonly("tree_nodes", &PySearchResult::tree_nodes, "nodes in the tree after the run")
      .def("__repr__", [](const PySearchResult& r) {
        return "SearchResult(actions=" + std::string(py::repr(r.actions)) + ", cost=" + std::to_string(r.cost) +
               ", iterations=" + std::to_string(r.iterations) + ", stop='" + r.stop + "')";
      });

  py::class_<PySearch>(m, "Search",
                       "The generic Monte Carlo Tree Search (mcts::Search) on a planning problem written in Python. "
                       "SLOW: every action list, successor and rollout is a Python call (tens of microseconds each, "
                       "against well under one for a C++ domain): for prototyping a domain, not for a robot's loop.\n\n"
                       "The domain is any object with\n"
                       "  actions(state) -> iterable of actions (empty: state is terminal),\n"
                       "  apply(state, action) -> the successor state (a new value: the tree keeps the old one),\n"
                       "  rollout(state, rng) -> float, the value of one random completion (rng: an mcts_gait.Rng "
                       "of its own).\n"
                       "States and actions are any Python values; actions are compared with ==. The search runs "
                       "with the GIL released and takes it for each call; an exception the domain raises ends the "
                       "run and reaches the caller unchanged. One call at a time per Search (another meanwhile, "
                       "from a thread or from the domain, is a RuntimeError); the tree's values are released as "
                       "soon as no node holds them.")
      .def(py::init<const py::object&, const mcts::Options&, const std::string&, const std::string&, std::size_t,
                    bool>(),
           py::arg("domain"), py::arg_v("options", mcts::Options{}, "SearchOptions()"), py::arg("select") = "lcb",
           py::arg("backup") = "mean", py::arg("expand_most") = 0, py::arg("expand_random_order") = true,
           "domain: the problem (see the class); options: SearchOptions (exploration, rollouts_per_node, seed, "
           "threads, ...; ValueError naming a bad one); select: 'lcb' to minimise a cost (the gait planner's) or "
           "'ucb1' to maximise a value; backup: 'mean' (one player) or 'negamax' (two players taking turns, each "
           "rollout valued for the player who moved into the state); expand_most: new children per expansion at "
           "most (0: all at once, in the domain's order); expand_random_order: shuffle them when capped.")
      .def("run", &PySearch::run, py::arg("root"), py::arg_v("budget", mcts::Budget{}, "Budget()"),
           "Start afresh from `root` and search within `budget` (a Budget). Returns a SearchResult.")
      .def("go_on", &PySearch::go_on, py::arg_v("budget", mcts::Budget{}, "Budget()"),
           "Go on searching the current tree (after advance(), or to spend more budget).")
      .def("advance", &PySearch::advance, py::arg("action"),
           "Re-root on the child `action` leads to, keeping its subtree; False when that child was never created "
           "(the tree restarts from apply(root, action)).")
      .def("reset", &PySearch::reset, py::arg("root"), "Drop the tree (its values released) and start from `root`.")
      .def("clear", &PySearch::clear, "Drop the tree: every state and action it held is released.")
      .def_property_readonly(
          "root", [](PySearch& s) { return s.read([](AnySearch& a) { return a.root_state(); }); },
          "the root state (None without a tree)")
      .def(
          "root_children", [](PySearch& s) { return s.read([](AnySearch& a) { return a.root_children(); }); },
          "The root's created children as (action, visits, mean value) tuples, in tree order.")
      .def(
          "graphviz", [](PySearch& s) { return s.read([](AnySearch& a) { return a.graphviz(); }); },
          "The tree as Graphviz DOT text (edges labelled with str(action)).")
      .def_property_readonly(
          "options", [](PySearch& s) { return s.get().options(); }, "the SearchOptions, as validated (a copy)")
      .def_property_readonly(
          "minimizes", [](PySearch& s) { return s.get().minimizes(); }, "True for 'lcb' (costs), False for 'ucb1'")
      .def("close", &PySearch::close, "Drop the tree and stop the threads. Idempotent.")
      .def(
          "__enter__", [](PySearch& s) -> PySearch& { return s; }, py::return_value_policy::reference)
      .def("__exit__", [](PySearch& s, const py::args&) { s.close(); });
}

}  // namespace mcts_gait_python
