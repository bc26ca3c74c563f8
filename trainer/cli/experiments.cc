#include "experiments.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "factorial.h"
#include "fsrl/learning/sarsa.h"
#include "fsrl/learning/parallel.h"
#include "fsrl/run/evaluate.h"
#include "training_ui.h"

namespace fsrl::trainer::cli {
namespace {

struct Condition {
  std::string slug, label, script, kernel;
  std::vector<std::string> overrides;  ///< over the experiment's --set
  int cell = -1;                       ///< figure5-factorial: index into factorial_cells()
};

bool is_factorial(const std::string& name) {
  return name == "figure5-factorial" || name == "figure5-factorial-default";
}

std::vector<Condition> conditions(const std::string& name, const std::vector<double>& alphas) {
  if (is_factorial(name)) {
    const char* script = name == "figure5-factorial" ? "inwalk_kick.lua" : "inwalk_kick_sharp.lua";
    const auto cells = factorial_cells(alphas);
    std::vector<Condition> c;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const FactorialCell& f = cells[i];
      c.push_back({f.slug(), f.slug(), script, f.kernel, f.overrides(), static_cast<int>(i)});
    }
    return c;
  }
  if (name == "figure4") {
    return {{"proposed", "proposed model (Gaussian RBF)", "inwalk_kick.lua", "gaussian", {}, -1},
            {"base", "base model (Gaussian RBF)", "inwalk_kick_base.lua", "gaussian", {}, -1}};
  }
  if (name == "figure5" || name == "figure5-default") {
    // The paper's scenario (K = 50), or the default one, where learning works, each kernel over
    // normalised features as Table 2's (the default's own basis is not: docs/results.md).
    const bool paper = name == "figure5";
    const char* script = paper ? "inwalk_kick.lua" : "inwalk_kick_sharp.lua";
    std::vector<Condition> c;
    for (const char* k : {"gaussian", "gaussian3sigma", "epanechnikov", "cosine", "triangular"}) {
      c.push_back({k, k, script, k, paper ? std::vector<std::string>{} : std::vector<std::string>{"basis.normalised=true"}, -1});
    }
    return c;
  }
  if (name == "kick-reliability") {
    return {{"k500", "K = 500 (the previous default)", "inwalk_kick_k500.lua", "", {}, -1},
            {"sharp", "sharpened touch reward (the default)", "inwalk_kick_sharp.lua", "", {}, -1}};
  }
  return {{"drl", "D-RL (2 agents x 3 actions)", "mountain_car_3d.lua", "", {}, -1},
          {"drl-own", "D-RL, each agent its own axis", "mountain_car_3d_own_axis.lua", "", {}, -1},
          {"crl5", "C-RL (5 joint actions)", "mountain_car_3d_crl5.lua", "", {}, -1},
          {"crl9", "C-RL (9 joint actions)", "mountain_car_3d_crl9.lua", "", {}, -1}};
}

// The q-quantile of `v` (linear between order statistics, as numpy's default).
double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double at = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(at);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (at - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// The held-out metrics of an evaluation: goal rate, DistanceError, AngleError.
std::array<double, 3> held_out_metrics(const EvaluationResult& r) {
  return {r.mean_of("goal"), r.mean_of("distance_error"), r.mean_of("angle_error")};
}

std::vector<std::string> joined(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// kick-reliability: every trial's model of every condition on the held-out starts, the
// oracle's ceiling on the same starts, the distributions over trials. Returns each condition's
// rows (goal rate, DistanceError, AngleError per trial); `plot`: reliability.png too.
std::vector<std::vector<std::array<double, 3>>> reliability(const ExperimentOptions& o,
                                                            const std::vector<Condition>& conditions, bool plot) {
  std::vector<std::vector<std::array<double, 3>>> all;
  namespace fs = std::filesystem;
  std::ofstream csv(fs::path(o.out) / "reliability.csv"), md(fs::path(o.out) / "reliability.md");
  csv << "condition,trial,seed,goal,distance_error,angle_error\n";
  md << "Held-out starts: evaluate --seed " << o.held_out_seed << " -n " << o.held_out_episodes
     << ", greedy through the runtime; over trials: median [10th, 90th percentile].\n\n"
     << "| condition | trials | goal rate | DistanceError | AngleError |\n|---|---|---|---|---|\n";
  char buf[256];
  for (const Condition& c : conditions) {
    const fs::path folder = fs::path(o.out) / c.slug;
    std::vector<std::array<double, 3>> rows(static_cast<std::size_t>(o.trials));
    std::printf("\n=== %s: %d trials on %d held-out starts\n", c.label.c_str(), o.trials, o.held_out_episodes);
    std::fflush(stdout);
    parallel_for(o.trials, o.jobs, [&](int t) {
      EvaluationOptions e;
      char name[32];
      std::snprintf(name, sizeof name, "trial-%02d.h5", t + 1);
      e.model = (folder / name).string();
      e.scenario = (fs::path(o.scripts) / c.script).string();
      e.episodes = o.held_out_episodes;
      e.seed = o.held_out_seed;
      e.overrides = joined(o.overrides, c.overrides);
      rows[static_cast<std::size_t>(t)] = held_out_metrics(evaluate(e));
    });
    std::array<std::vector<double>, 3> columns;
    for (std::size_t t = 0; t < rows.size(); ++t) {
      std::snprintf(buf, sizeof buf, "%s,%zu,%llu,%.4f,%.4f,%.4f\n", c.slug.c_str(), t + 1,
                    static_cast<unsigned long long>(o.seed + t), rows[t][0], rows[t][1], rows[t][2]);
      csv << buf;
      for (std::size_t k = 0; k < 3; ++k) columns[k].push_back(rows[t][k]);
    }
    md << "| " << c.label << " | " << rows.size() << " |";
    for (const auto& col : columns) {
      std::snprintf(buf, sizeof buf, " %.3f [%.3f, %.3f] |", quantile(col, 0.5), quantile(col, 0.1), quantile(col, 0.9));
      md << buf;
    }
    md << "\n";
    all.push_back(std::move(rows));
  }
  // The ceiling: the oracle on the same starts (the starts do not depend on the condition).
  std::printf("\n=== the oracle on the same %d starts\n", o.held_out_episodes);
  std::fflush(stdout);
  EvaluationOptions e;
  e.scenario = (fs::path(o.scripts) / conditions.back().script).string();
  e.episodes = o.held_out_episodes;
  e.seed = o.held_out_seed;
  e.overrides = o.overrides;
  e.oracle = true;
  const auto oracle = held_out_metrics(evaluate(e));
  std::snprintf(buf, sizeof buf, "oracle,0,0,%.4f,%.4f,%.4f\n", oracle[0], oracle[1], oracle[2]);
  csv << buf;
  std::snprintf(buf, sizeof buf, "| the oracle (evaluate --oracle) | | %.3f | %.3f | %.3f |\n", oracle[0], oracle[1], oracle[2]);
  md << buf;
  csv.close();
  md.close();
  std::printf("\n%s/reliability.md:\n", o.out.c_str());
  std::ifstream in(fs::path(o.out) / "reliability.md");
  std::printf("%s", std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()).c_str());
  const std::string png = (fs::path(o.out) / "reliability.png").string();
  if (plot && run_plot_script("plot_reliability.py", {"--title", o.name + ": held-out goal rate per trial", "-o", png,
                                                       (fs::path(o.out) / "reliability.csv").string()})) {
    std::printf("plot: %s\n", png.c_str());
  }
  return all;
}

}  // namespace

bool run_experiment(const ExperimentOptions& o) {
  namespace fs = std::filesystem;
  fs::create_directories(o.out);
  std::vector<std::pair<std::string, std::string>> plotted;
  std::vector<std::pair<Condition, Curves>> done;
  std::vector<std::pair<Condition, std::string>> diverged;  // factorial cells, with the error
  const std::vector<Condition> all = conditions(o.name, o.alphas);
  for (const Condition& c : all) {
    std::printf("\n=== %s: %s, %d trials\n", o.name.c_str(), c.label.c_str(), o.trials);
    std::fflush(stdout);
    RunOptions run;
    run.validation_episodes = 0;  // the curves are the result; model.h5 is not used
    // A factorial's cells share their scenario's random policy: its heat map does not show it.
    if (c.cell >= 0) run.random_policy_episodes = 0;
    run.scenario = (fs::path(o.scripts) / c.script).string();
    run.out = (fs::path(o.out) / c.slug).string();
    run.trials = o.trials;
    run.jobs = o.jobs;
    run.seed = o.seed;
    run.episodes = o.episodes;
    run.kernel = c.kernel;
    run.overrides = joined(o.overrides, c.overrides);
    run.label = c.label;
    run.resume = o.resume;
    run.overwrite = o.overwrite;
    run.runner = o.runner;
    RunResult r;
    try {
      if (!train_with_progress(run, o.quiet, r)) {
        std::fprintf(stderr, "interrupted: continue with --resume\n");
        return false;
      }
    } catch (const LearningDiverged& e) {
      if (c.cell < 0) throw;
      // A factorial cell whose step size is too large for its features: a result, not an end.
      std::printf("%s: %s (the cell is reported as diverged)\n", c.slug.c_str(), e.what());
      diverged.push_back({c, e.what()});
      continue;
    }
    print_run_summary(r, run.out);
    plotted.push_back({c.label, run.out + "/curves.h5"});
    done.push_back({c, r.curves});
  }
  // Tables: the first and the last tenth of each condition's episodes (conditions may train
  // for different lengths), mean and standard error over trials.
  if (done.empty()) throw Error(o.name + ": every condition's learning diverged");
  const Curves& any = done.front().second;
  std::vector<std::string> cols = headline(any.headline_metrics);
  std::ofstream md(fs::path(o.out) / "table.md"), csv(fs::path(o.out) / "table.csv");
  if (!o.overrides.empty()) {
    md << "Every condition with";
    for (const std::string& set : o.overrides) md << " --set " << set;
    md << ".\n\n";
  }
  md << "| condition | trials | episodes |";
  csv << "condition,trials,episodes";
  for (const auto& col : cols) {
    md << " " << col << " first tenth | " << col << " last tenth |";
    csv << "," << col << "_first_mean," << col << "_first_se," << col << "_last_mean," << col << "_last_se";
  }
  md << "\n|---|---|---|";
  for (std::size_t i = 0; i < cols.size(); ++i) md << "---|---|";
  md << "\n";
  csv << "\n";
  char buf[128];
  for (const auto& [c, curves] : done) {
    const std::size_t n = curves.episodes(), tenth = std::max<std::size_t>(1, n / 10);
    md << "| " << c.label << " | " << curves.trials.size() << " | " << n << " |";
    csv << c.slug << "," << curves.trials.size() << "," << n;
    for (const auto& col : cols) {
      const int k = curves.column(col);
      for (const auto& [first, last] : {std::pair{std::size_t{0}, tenth}, std::pair{n - tenth, n}}) {
        const double m = curves.mean(k, first, last), se = curves.standard_error(k, first, last);
        std::snprintf(buf, sizeof buf, " %.3f +- %.3f |", m, se);
        md << buf;
        std::snprintf(buf, sizeof buf, ",%.6g,%.6g", m, se);
        csv << buf;
      }
    }
    md << "\n";
    csv << "\n";
  }
  md.close();
  csv.close();
  std::printf("\n%s/table.md:\n", o.out.c_str());
  std::ifstream in(fs::path(o.out) / "table.md");
  std::printf("%s", std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()).c_str());
  // Held-out goal rates: every trial's model, beside the oracle's.
  if (is_factorial(o.name)) {
    // 45 or more conditions: the heat map instead of the curves and the per-trial plot.
    std::vector<Condition> trained;
    for (const auto& d : done) trained.push_back(d.first);
    const auto held_out = reliability(o, trained, false);
    const auto cells = factorial_cells(o.alphas);
    std::vector<CellResult> results;
    for (std::size_t i = 0; i < done.size(); ++i) {
      results.push_back({cells[static_cast<std::size_t>(done[i].first.cell)], done[i].second, held_out[i], {}});
    }
    for (const auto& [c, why] : diverged) results.push_back({cells[static_cast<std::size_t>(c.cell)], {}, {}, why});
    std::string title = o.name + ": " + all.front().script + ", " + std::to_string(o.trials) + " trials per cell";
    if (!any.summary.empty()) title += " (" + any.summary + ")";
    write_factorial(o.out, title, results);
    return true;
  }
  const std::string png = (fs::path(o.out) / "figure.png").string();
  if (plot_curves(plotted, png, o.name)) std::printf("plot: %s\n", png.c_str());
  if (o.name == "kick-reliability" || o.name == "figure5-default") reliability(o, all, true);
  return true;
}

}  // namespace fsrl::trainer::cli
