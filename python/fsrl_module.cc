// The extension fsrl._fsrl (pybind11) under the package fsrl (fsrl/__init__.py): the runtime's
// validated load, decisions one at a time and in batches, what a model holds, training runs
// through the trainer's core, and a scenario one step at a time (KickEnv's engine). docs/python.md.
//
// Errors: every fsrl::Error (a malformed file, a missing plugin, golden examples that do not
// match) is raised as fsrl.Error with the runtime's message, a bad scenario as fsrl.ScriptError
// (a kind of fsrl.Error); a state the runtime refuses (wrong length, NaN, outside a discrete
// dimension) as ValueError naming the row and why.
// Thread safety: a Policy is immutable; decide_batch releases the GIL, so Python threads may
// decide on one Policy at once (each call has its own workspace).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "fsrl/error.h"
#include "fsrl/policy.h"
#include "fsrl/version.h"
#include "fsrl/learning/record.h"
#include "fsrl/run/scenario_stepper.h"
#include "fsrl/run/training_run.h"
#include "fsrl/model_tools/model_json.h"

namespace py = pybind11;

namespace {

using Floats = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The per-call result arrays: actions [rows x agents] int32, Q-values [rows x total] float32.
struct Batch {
  py::array_t<std::int32_t> actions;
  py::array_t<float> q;
};

[[noreturn]] void refuse_state(std::size_t row, fsrl::DecideStatus status) {
  throw py::value_error("state " + std::to_string(row) + ": " + fsrl::to_string(status));
}

// Every row, with a workspace of its own and without the GIL, into new [rows x ...] arrays.
Batch decide_rows(const fsrl::Policy& policy, const double* states, std::size_t rows, std::size_t dims) {
  const std::size_t agents = policy.num_agents(), total = policy.total_actions();
  Batch b{py::array_t<std::int32_t>({rows, agents}), py::array_t<float>({rows, total})};
  std::int32_t* actions = b.actions.mutable_data();
  float* q = b.q.mutable_data();
  std::size_t failed_row = 0;
  fsrl::DecideStatus failed = fsrl::DecideStatus::kOk;
  {
    py::gil_scoped_release release;
    fsrl::Workspace ws(policy);
    for (std::size_t r = 0; r < rows; ++r) {
      const fsrl::DecideStatus st = fsrl::decide(policy, {states + r * dims, dims}, ws);
      if (st != fsrl::DecideStatus::kOk) {
        failed = st;
        failed_row = r;
        break;
      }
      std::copy(ws.actions().begin(), ws.actions().end(), actions + r * agents);
      std::copy(ws.q_values().begin(), ws.q_values().end(), q + r * total);
    }
  }
  if (failed != fsrl::DecideStatus::kOk) refuse_state(failed_row, failed);
  return b;
}

// fsrl.train: a training run on its own thread while this one, holding the GIL only to look,
// watches for Ctrl-C (KeyboardInterrupt): then the trials checkpoint and stop, and it is raised.
py::dict train(const std::string& scenario, const std::string& out, int trials, std::uint64_t seed,
               std::int64_t episodes, int jobs, const std::string& kernel, int validate, bool resume,
               std::int64_t models_every, bool overwrite, const std::vector<std::string>& overrides) {
  fsrl::trainer::RunOptions o;
  o.scenario = scenario;
  o.out = out;
  o.trials = trials;
  o.seed = seed;
  o.episodes = episodes;
  o.jobs = jobs > 0 ? jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  o.kernel = kernel;
  o.validation_episodes = validate;
  o.resume = resume;
  o.overwrite = overwrite;
  o.models_every = models_every;
  o.overrides = overrides;
  if (trials < 1) throw py::value_error("train: trials must be at least 1");
  if (models_every < 0) throw py::value_error("train: models_every must be 0 (none) or a number of episodes");
  std::atomic<bool> stop{false}, done{false};
  o.stop = &stop;
  fsrl::trainer::RunResult r;
  std::exception_ptr error;
  bool interrupted = false;
  {
    py::gil_scoped_release release;
    std::thread run([&] {
      try {
        r = fsrl::trainer::run_training(o);
      } catch (...) {
        error = std::current_exception();
      }
      done = true;
    });
    while (!done) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      py::gil_scoped_acquire look;
      if (!interrupted && PyErr_CheckSignals() != 0) {
        interrupted = true;
        stop = true;
        PyErr_Clear();
      }
    }
    run.join();
  }
  if (error) std::rethrow_exception(error);
  if (interrupted || !r.complete) {
    PyErr_SetString(PyExc_KeyboardInterrupt, ("train: stopped; the checkpoints are in " + out +
                                              "/checkpoints, continue with resume=True").c_str());
    throw py::error_already_set();
  }
  py::dict d;
  d["model"] = out + "/model.h5";
  d["curves"] = out + "/curves.h5";
  d["best_trial"] = r.best_trial + 1;  // numbered as the files are: trial-01.h5 is 1
  d["seeds"] = r.curves.seeds;
  d["columns"] = r.curves.columns;
  d["validation_score"] = r.validation_score;
  d["seconds"] = r.seconds;
  return d;
}

// A loaded policy as Python holds it (the runtime hands out shared_ptr<const Policy>).
// One decision at a time runs under the GIL (releasing it would cost more than the decision)
// in the policy's own workspace, which the GIL guards; batches have workspaces of their own.
struct PyPolicy {
  explicit PyPolicy(std::shared_ptr<const fsrl::Policy> p) : policy(std::move(p)), ws(*policy) {}
  std::shared_ptr<const fsrl::Policy> policy;
  fsrl::Workspace ws;
};

}  // namespace

PYBIND11_MODULE(_fsrl, m) {
  m.doc() = "fsrl: decentralized RL over finite-support basis functions; the runtime's policies";
  m.attr("version") = fsrl::version();
  static py::exception<fsrl::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<fsrl::trainer::ScriptError> script_error(m, "ScriptError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const fsrl::trainer::ScriptError& e) {
      PyErr_SetString(script_error.ptr(), e.what());
    } catch (const fsrl::Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });
  py::class_<fsrl::trainer::ScenarioStepper>(m, "ScenarioStepper",
                                         "A scenario one step at a time (fsrl/run/scenario_stepper.h); "
                                         "fsrl.KickEnv wraps it in the Gymnasium API.")
      .def(py::init([](const std::string& scenario, std::uint64_t seed) {
             return std::make_unique<fsrl::trainer::ScenarioStepper>(scenario, seed);
           }),
           py::arg("scenario"), py::arg("seed"))
      .def_property_readonly("action_counts", &fsrl::trainer::ScenarioStepper::action_counts)
      .def_property_readonly("agent_names", &fsrl::trainer::ScenarioStepper::agent_names)
      .def_property_readonly("metric_names", &fsrl::trainer::ScenarioStepper::metric_names)
      .def_property_readonly("environment", [](const fsrl::trainer::ScenarioStepper& e) { return e.spec().environment; })
      .def_property_readonly("name", [](const fsrl::trainer::ScenarioStepper& e) { return e.spec().name; })
      .def_property_readonly("state", [](const fsrl::trainer::ScenarioStepper& e) {
        py::list dims;
        for (const fsrl::StateDim& d : e.spec().state) {
          py::dict x;
          x["name"] = d.name;
          x["unit"] = d.unit;
          x["kind"] = d.kind == fsrl::StateDim::Kind::kContinuous ? "continuous" : "discrete";
          x["count"] = d.count;
          x["min"] = d.min;
          x["max"] = d.max;
          dims.append(x);
        }
        return dims;
      })
      .def(
          "reset",
          [](fsrl::trainer::ScenarioStepper& e, std::optional<std::uint64_t> seed) {
            const auto s = e.reset(seed);
            return py::array_t<double>(static_cast<py::ssize_t>(s.size()), s.data());
          },
          py::arg("seed") = py::none())
      .def(
          "step",
          [](fsrl::trainer::ScenarioStepper& e, const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& a) {
            if (a.ndim() != 1) throw py::value_error("step: one action index per agent, as a 1-D array");
            const auto r = e.step({a.data(), static_cast<std::size_t>(a.shape(0))});
            const auto s = e.state();
            const auto rw = e.rewards();
            return py::make_tuple(py::array_t<double>(static_cast<py::ssize_t>(s.size()), s.data()), r.reward,
                                  r.terminated, r.truncated,
                                  py::array_t<double>(static_cast<py::ssize_t>(rw.size()), rw.data()));
          },
          py::arg("actions"))
      .def_property_readonly("draws", &fsrl::trainer::ScenarioStepper::draws)
      .def("set_recording", &fsrl::trainer::ScenarioStepper::set_recording, py::arg("on"))
      .def("picture", &fsrl::trainer::ScenarioStepper::picture, py::arg("title"))
      .def("metrics", [](const fsrl::trainer::ScenarioStepper& e) {
        const auto names = e.metric_names();
        std::vector<double> v(names.size());
        e.metrics(v);
        py::dict d;
        for (std::size_t i = 0; i < names.size(); ++i) d[py::str(names[i])] = v[i];
        return d;
      });
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const fsrl::UsageError& e) {
      PyErr_SetString(PyExc_RuntimeError, e.what());
    }
  });

  m.def("train", &train, py::arg("scenario"), py::arg("out"), py::arg("trials") = 1, py::arg("seed") = 1,
        py::arg("episodes") = 0, py::arg("jobs") = 0, py::arg("kernel") = "", py::arg("validate") = 100,
        py::arg("resume") = false, py::arg("models_every") = 0, py::arg("overwrite") = false,
        py::arg("overrides") = std::vector<std::string>{},
        "A training run as `fsrl-train train` does it (fsrl/run/training_run.h): `trials` trials of "
        "the scenario (seeds seed, seed+1, ...), `episodes` each (0: the scenario's), on `jobs` threads "
        "(0: the cores), model.h5 picked on `validate` greedy validation episodes per trial (0: by the "
        "training curves); the same files in `out`, with `models_every` > 0 also each trial's model after "
        "every that many episodes in `out`/intermediate/ (trial-01-episode-000250.h5 ...). Returns a dict: model, curves, best_trial (numbered as the files, trial-01.h5 is 1), seeds, "
        "columns, validation_score, seconds. `overrides`: [\"learning.alpha=0.2\", ...] over the scenario's "
        "declarations, as `fsrl-train train --set`. A folder that holds a run is refused (fsrl.Error) unless resume=True "
        "(go on) or overwrite=True (start over). Raises fsrl.ScriptError for a bad scenario, fsrl.Error for "
        "other bad input; Ctrl-C checkpoints the trials and raises KeyboardInterrupt (resume=True goes on).");

  py::class_<PyPolicy>(m, "Policy",
                       "A loaded, validated policy: the model, its basis plugin, the fused weights. Immutable.")
      .def_static(
          "load",
          [](const std::string& path, bool trusted) {
            py::gil_scoped_release release;  // the check runs in a child process
            return PyPolicy(trusted ? fsrl::Policy::load_trusted(path) : fsrl::Policy::load(path));
          },
          py::arg("path"), py::arg("trusted") = false,
          "Reads and validates a model file (the runtime's checks, golden examples included) and finds "
          "its kernel's plugin. By default as untrusted input: staged, checked in the validator child "
          "(a file that crashes or hangs libhdf5 is refused there) and read from the same copy. "
          "trusted=True reads it in this process, for files you made (a crafted file can then crash the "
          "interpreter). Raises fsrl.Error with the runtime's message.")
      .def_property_readonly("state_dims", [](const PyPolicy& p) { return p.policy->model().state.size(); })
      .def_property_readonly("num_agents", [](const PyPolicy& p) { return p.policy->num_agents(); })
      .def_property_readonly("total_actions", [](const PyPolicy& p) { return p.policy->total_actions(); })
      .def(
          "action_values",
          [](const PyPolicy& self, std::size_t agent) {
            const fsrl::Policy& p = *self.policy;
            if (agent >= p.num_agents()) throw py::index_error("agent " + std::to_string(agent) + " of " + std::to_string(p.num_agents()));
            const fsrl::Agent& a = p.model().agents[agent];
            py::array_t<double> v({a.num_actions(), a.num_outputs()});
            std::copy(a.action_values.begin(), a.action_values.end(), v.mutable_data());
            return v;
          },
          py::arg("agent"), "What agent k's actions command: float64 [actions, outputs] (e.g. vx in mm/s).")
      .def(
          "decide",
          [](PyPolicy& self, const Floats& state) {
            if (state.ndim() != 1) throw py::value_error("decide: a state is one row; decide_batch takes [n, dims]");
            const fsrl::DecideStatus st =
                fsrl::decide(*self.policy, {state.data(), static_cast<std::size_t>(state.shape(0))}, self.ws);
            if (st != fsrl::DecideStatus::kOk) refuse_state(0, st);
            const auto a = self.ws.actions();
            const auto q = self.ws.q_values();
            return py::make_tuple(py::array_t<std::int32_t>(static_cast<py::ssize_t>(a.size()), a.data()),
                                  py::array_t<float>(static_cast<py::ssize_t>(q.size()), q.data()));
          },
          py::arg("state"),
          "One decision: (actions int32 [agents], q float32 [total_actions]), the greedy action of "
          "each agent (the lowest index among equal maxima) and every agent's Q-values one after the other.")
      .def(
          "decide_batch",
          [](const PyPolicy& self, const Floats& states) {
            const fsrl::Policy& p = *self.policy;
            if (states.ndim() != 2) throw py::value_error("decide_batch: states must be [n, dims]");
            Batch b = decide_rows(p, states.data(), static_cast<std::size_t>(states.shape(0)),
                                  static_cast<std::size_t>(states.shape(1)));
            return py::make_tuple(b.actions, b.q);
          },
          py::arg("states"),
          "Decisions for every row of states [n, dims] (float64; other dtypes are converted once): "
          "(actions int32 [n, agents], q float32 [n, total_actions]). Releases the GIL; a C-contiguous "
          "float64 array is read in place.")
      .def(
          "inspect",
          [](const PyPolicy& self) {
            return py::module_::import("json").attr("loads")(fsrl::model_json(self.policy->model()).dump(
                -1, ' ', false, nlohmann::json::error_handler_t::replace));
          },
          "What the model holds, as `fsrl-runtime inspect --json` prints it, as a dict.");
}
