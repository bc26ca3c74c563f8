// fsrl-train: train a scenario, evaluate a model through the runtime, reproduce the paper.
// Exit codes: 0 done; 1 bad input (model, plugin, checkpoint, files); 2 usage; 3 the scenario
// script failed (or was stopped by a limit); 130 interrupted (checkpoints written).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <thread>

#include "experiments.h"
#include "report.h"
#include "fsrl/error.h"
#include "fsrl/learning/environment.h"
#include "fsrl/run/evaluate.h"
#include "fsrl/scenario/scenario.h"
#include "fsrl/run/training_run.h"
#include "fsrl/version.h"
#include "paths.h"
#include "training_ui.h"
#ifdef FSRL_WITH_MPI
#include "mpi_cluster.h"
#endif

namespace fsrl::trainer::cli {
namespace {

int cmd_train(const std::string& scenario, RunOptions o, bool quiet, bool plot) {
  o.scenario = scenario;
  RunResult r;
  if (!train_with_progress(o, quiet, r)) {
    std::fprintf(stderr, "interrupted: checkpoints are in %s/checkpoints; continue with --resume\n",
                 o.out.c_str());
    return kExitInterrupted;
  }
  print_run_summary(r, o.out);
  std::string png;
  if (plot) {
    png = o.out + "/curves.png";
    if (plot_curves({{r.curves.label, o.out + "/curves.h5"}}, png, "learning curves: " + r.curves.label)) {
      std::printf("plot: %s\n", png.c_str());
    } else {
      png.clear();
    }
  }
  std::printf("report: %s\n", write_report(o, r, png).c_str());
  return 0;
}

int cmd_evaluate(const EvaluationOptions& o, bool json) {
  const EvaluationResult r = evaluate(o);
  auto at = [&](const std::string& name) {
    for (std::size_t i = 0; i < r.metrics.size(); ++i) {
      if (r.metrics[i] == name) return static_cast<int>(i);
    }
    return -1;
  };
  if (json) {
    nlohmann::json j;
    j["model"] = o.random_policy ? "random policy" : o.oracle ? "oracle" : o.model;
    j["scenario"] = o.scenario;
    j["episodes"] = o.episodes;
    j["seed"] = o.seed;
    for (std::size_t i = 0; i < r.metrics.size(); ++i) {
      j["metrics"][r.metrics[i]] = {{"mean", r.mean[i]}, {"standard_error", r.standard_error[i]}};
    }
    if (!o.random_policy && !o.oracle) j["decision_ns"] = {{"median", r.decide_ns_median}, {"p99", r.decide_ns_p99}};
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf("%s, %d %sepisodes from the random starts of %s (seed %llu)\n\n",
              o.random_policy ? "a uniformly random policy" : o.oracle ? "the oracle (best candidate per start)" : o.model.c_str(),
              o.episodes, o.random_policy || o.oracle ? "" : "greedy ", o.scenario.c_str(),
              static_cast<unsigned long long>(o.seed));
  // The kick's and the Mountain Car's metrics under the paper's names; a scenario whose
  // headline metrics are others (declared in Lua) gets those, by their own names.
  const std::vector<std::pair<std::string, std::string>> known = {
      {"distance_error", "DistanceError"}, {"angle_error", "AngleError"}, {"goal", "goal rate"},
      {"touched", "touch rate"},           {"steps", "steps"},            {"return", "return"},
      {"decisions", "decisions"}};
  const bool own = std::any_of(r.headline_metrics.begin(), r.headline_metrics.end(), [&](const std::string& m) {
    return std::none_of(known.begin(), known.end(), [&](const auto& k) { return k.first == m; });
  });
  std::vector<std::pair<std::string, std::string>> rows;
  if (own) {
    for (const std::string& m : r.headline_metrics) rows.emplace_back(m, m);
    rows.emplace_back("return", "return");
    rows.emplace_back("decisions", "decisions");
  } else {
    rows = known;
  }
  for (const auto& [key, label] : rows) {
    const int i = at(key);
    if (i < 0) continue;
    const auto k = static_cast<std::size_t>(i);
    std::printf("  %-14s %10.3f +- %.3f\n", label.c_str(), r.mean[k], r.standard_error[k]);
  }
  if (!o.random_policy && !o.oracle) {
    std::printf("  %-14s %10.0f ns median, %.0f ns p99 (runtime decide: features, Q-values, argmax)\n",
                "decision", r.decide_ns_median, r.decide_ns_p99);
  }
  if (!o.svg.empty()) std::printf("\npicture of the first episode with a touch: %s\n", o.svg.c_str());
  if (!o.gallery.empty()) std::printf("gallery of the first episodes and the map of starts: %s\n", o.gallery.c_str());
  if (!o.html.empty()) std::printf("3-D replays of the first %d episodes: %s\n", std::min(o.html_episodes, o.episodes), o.html.c_str());
  return 0;
}

}  // namespace
}  // namespace fsrl::trainer::cli

int main(int argc, char** argv) {
  using namespace fsrl::trainer;
  using namespace fsrl::trainer::cli;
  const std::string resume = resume_command(argc, argv);
#ifdef FSRL_WITH_MPI
  // Under mpirun every rank parses the same command line; rank 0 runs it, the others serve
  // its trials (docs/scale-out.md).
  std::unique_ptr<mpi::Cluster> cluster;
  try {
    cluster = mpi::Cluster::join_if_launched(&argc, &argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
#endif
  CLI::App app{"fsrl-train: learn behaviours offline from Lua scenarios (Sarsa(lambda), D-RL over "
               "finite-support bases), evaluate models through the runtime, reproduce the paper"};
  app.set_version_flag("--version", std::string("fsrl-train ") + fsrl::version());
  app.set_help_all_flag("--help-all", "Print the help of every subcommand and exit (the man page's text)");
  app.require_subcommand(1);
  // A scenario is a file, or the name of a shipped one (paths.h).
  const CLI::Validator scenario_file(
      [](std::string& given) {
        const std::string found = find_scenario(given);
        if (found.empty()) {
          return "no scenario file '" + given + "', nor a scenario of that name in " + scenarios_dir();
        }
        given = found;
        return std::string();
      },
      "SCENARIO");

  RunOptions run;
  run.jobs = 0;  // unless -j: the cores (below)
  std::string scenario;
  bool quiet = false, no_plot = false;
  auto* train = app.add_subcommand("train", "train a scenario: N trials in parallel, checkpointed");
  train->add_option("scenario", scenario, "scenario script: a file, or the name of a shipped one (in $FSRL_SCRIPTS, else the installed "
                    "share/fsrl/scenarios, else the source tree's scripts/)")
      ->required()
      ->transform(scenario_file);
  train->add_option("-o,--out", run.out, "output folder")->required();
  train->add_option("--trials", run.trials, "independent trials (seeds seed, seed+1, ...)")->capture_default_str()->check(CLI::Range(1, 1000));
  train->add_option("-j,--jobs", run.jobs, "threads (default: the cores)")->check(CLI::Range(1, 256));
  train->add_option("--seed", run.seed, "seed of the first trial")->capture_default_str();
  train->add_option("--episodes", run.episodes, "episodes per trial (default: the scenario's)")->check(CLI::Range(1, 100000000));
  train->add_option("--kernel", run.kernel, "basis kernel plugin (default: the scenario's)");
  train->add_option("--set", run.overrides,
                    "SECTION.KEY=VALUE over the scenario's declarations (scenario, basis, learning, noise), e.g. "
                    "--set learning.alpha=0.2 --set basis.kernel=cosine: checked as the script's own; "
                    "recorded in the models' provenance; a resume needs the same")
      ->take_all();
  train->add_option("--checkpoint-every", run.checkpoint_every, "episodes between checkpoints")->capture_default_str()->check(CLI::Range(1, 100000000));
  train->add_option("--models-every", run.models_every, "also write each trial's model after every N episodes (OUT/intermediate/trial-01-episode-000250.h5 ...), to evaluate what it knew then")->check(CLI::Range(1, 100000000));
  run.validation_episodes = 100;
  train->add_option("--validate", run.validation_episodes,
                    "greedy episodes per trial on validation starts to pick model.h5 by (0: by the "
                    "training curves)")->capture_default_str()->check(CLI::Range(0, 1000000));
  train->add_option("--validation-seed", run.validation_seed, "seed of the validation starts")->capture_default_str();
  train->add_option("--random-level", run.random_policy_episodes,
                    "episodes of a uniformly random policy on the validation starts, the curves' "
                    "baseline (0: none)")->capture_default_str()->check(CLI::Range(0, 1000000));
  train->add_flag("--resume", run.resume, "continue from the checkpoints in the output folder");
  train->add_flag("--overwrite", run.overwrite,
                  "start over in an output folder that holds a run (its checkpoints, models and curves are removed)")
      ->excludes("--resume");
  train->add_flag("-q,--quiet", quiet, "no progress output");
  train->add_flag("--no-plot", no_plot, "do not draw curves.png");

  EvaluationOptions eval;
  eval.limits = cli_limits();
  bool json = false;
  auto* evaluate_cmd = app.add_subcommand("evaluate", "run a model file through the runtime in the simulator, greedily");
  evaluate_cmd->add_option("model", eval.model, "model file (.h5)");
  evaluate_cmd->add_option("-s,--scenario", eval.scenario, "scenario giving the starts and features (a file, or a shipped one's name)")
      ->required()
      ->transform(scenario_file);
  evaluate_cmd->add_option("-n,--episodes", eval.episodes, "episodes")->capture_default_str()->check(CLI::Range(1, 1000000));
  evaluate_cmd->add_option("--seed", eval.seed, "seed of the starts")->capture_default_str();
  evaluate_cmd->add_option("--set", eval.overrides, "SECTION.KEY=VALUE over the scenario's declarations (as train's)")
      ->take_all();
  evaluate_cmd->add_option("--gallery", eval.gallery,
                           "draw the first 12 episodes side by side at one scale and a map of where every "
                           "episode started and how it went (SVG); the same --seed gives every model the same starts");
  auto* random_flag = evaluate_cmd->add_flag("--random", eval.random_policy, "a uniformly random policy instead of a model");
  evaluate_cmd->add_flag("--oracle", eval.oracle,
                         "the environment's oracle instead of a model: a controller that knows the world, "
                         "every candidate from every start, the best counted (the ceiling)")->excludes(random_flag);
  evaluate_cmd->add_option("--svg", eval.svg, "draw the first episode with a touch top-down (kick)");
  evaluate_cmd->add_option("--html", eval.html,
                           "3-D replays of the first episodes, selectable, in one self-contained page that opens "
                           "offline (kick, soccer field)");
  evaluate_cmd->add_option("--html-episodes", eval.html_episodes, "episodes in the --html page")
      ->capture_default_str()->check(CLI::Range(1, 1000));
  evaluate_cmd->add_flag("--json", json, "JSON instead of a table");

  ExperimentOptions exp;
  auto* experiment = app.add_subcommand("experiment", "reproduce a figure of the paper (or the Mountain Car validation)");
  experiment->add_option("name", exp.name, "figure4 | figure5 | figure5-default | figure5-factorial | figure5-factorial-default | mountain-car | kick-reliability")->required()->check(CLI::IsMember({"figure4", "figure5", "figure5-default", "figure5-factorial", "figure5-factorial-default", "mountain-car", "kick-reliability"}));
  experiment->add_option("--held-out-episodes", exp.held_out_episodes, "kick-reliability, figure5-default, figure5-factorial: held-out starts per trial")->capture_default_str()->check(CLI::Range(1, 100000));
  experiment->add_option("--held-out-seed", exp.held_out_seed, "kick-reliability, figure5-default, figure5-factorial: seed of the held-out starts")->capture_default_str();
  experiment->add_option("--alphas", exp.alphas, "figure5-factorial: step sizes to try in every cell besides the scenario's (a second table: each cell at its best)")
      ->delimiter(',')->check(CLI::Range(1e-9, 1.0));
  experiment->add_option("-o,--out", exp.out, "results folder")->required();
  experiment->add_option("--trials", exp.trials, "trials per condition")->capture_default_str()->check(CLI::Range(1, 1000));
  experiment->add_option("--episodes", exp.episodes, "episodes per trial (default: the scenarios')");
  experiment->add_option("-j,--jobs", exp.jobs, "threads (default: the cores)");
  experiment->add_option("--seed", exp.seed, "seed of the first trial")->capture_default_str();
  experiment->add_option("--scripts", exp.scripts, "scenario folder")->capture_default_str();
  experiment->add_option("--set", exp.overrides,
                         "SECTION.KEY=VALUE over every condition's scenario (as train's), its training and its "
                         "held-out evaluations")
      ->take_all();
  experiment->add_flag("--resume", exp.resume, "continue from checkpoints");
  experiment->add_flag("--overwrite", exp.overwrite, "start over where a run is found (its outputs are removed)")
      ->excludes("--resume");
  experiment->add_flag("-q,--quiet", exp.quiet, "no progress output");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;  // --help is not an error; a usage error is 2
  }
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  if (run.jobs <= 0) run.jobs = cores;
  if (exp.jobs <= 0) exp.jobs = cores;
#ifdef FSRL_WITH_MPI
  // A rank that is lost (killed, out of memory, its node gone) makes mpirun end every other rank:
  // whichever survive long enough say at once how to go on.
  install_stop_handlers(!cluster ? std::string()
                                 : "fsrl-train (rank " + std::to_string(cluster->rank()) +
                                       "): stopping (Ctrl-C, SIGTERM, or mpirun ending the job because a rank was "
                                       "lost): every trial keeps its last checkpoint; to go on, run under mpirun "
                                       "(any number of ranks) " + resume);
#else
  install_stop_handlers();
#endif
  try {
#ifdef FSRL_WITH_MPI
    if (cluster && cluster->rank() != 0) {
      cluster->serve(*experiment ? exp.jobs : run.jobs, cli_limits(), &stop_requested());
      return 0;
    }
    if (cluster) run.runner = exp.runner = &cluster->runner();
#endif
    if (*train) return cmd_train(scenario, run, quiet, !no_plot);
    if (*evaluate_cmd) {
      if (eval.model.empty() == !(eval.random_policy || eval.oracle)) {
        std::fprintf(stderr, "evaluate: give a model file, --random or --oracle (one of them)\n");
        return 2;
      }
      return cmd_evaluate(eval, json);
    }
    if (*experiment) return run_experiment(exp) ? 0 : kExitInterrupted;
  } catch (const ScriptError& e) {
    std::fprintf(stderr, "scenario error: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
