#include "experiments.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "training_ui.h"

namespace fsrl::trainer::cli {
namespace {

struct Condition {
  std::string slug, label, script, kernel;
};

std::vector<Condition> conditions(const std::string& name) {
  if (name == "figure4") {
    return {{"proposed", "proposed model (Gaussian RBF)", "inwalk_kick.lua", "gaussian"},
            {"base", "base model (Gaussian RBF)", "inwalk_kick_base.lua", "gaussian"}};
  }
  if (name == "figure5") {
    std::vector<Condition> c;
    for (const char* k : {"gaussian", "gaussian3sigma", "epanechnikov", "cosine", "triangular"}) {
      c.push_back({k, k, "inwalk_kick.lua", k});
    }
    return c;
  }
  return {{"drl", "D-RL (2 agents x 3 actions)", "mountain_car_3d.lua", ""},
          {"crl5", "C-RL (5 joint actions)", "mountain_car_3d_crl5.lua", ""},
          {"crl9", "C-RL (9 joint actions)", "mountain_car_3d_crl9.lua", ""}};
}

}  // namespace

bool run_experiment(const ExperimentOptions& o) {
  namespace fs = std::filesystem;
  fs::create_directories(o.out);
  std::vector<std::pair<std::string, std::string>> plotted;
  std::vector<std::pair<Condition, Curves>> done;
  for (const Condition& c : conditions(o.name)) {
    std::printf("\n=== %s: %s, %d trials\n", o.name.c_str(), c.label.c_str(), o.trials);
    std::fflush(stdout);
    RunOptions run;
    run.scenario = (fs::path(o.scripts) / c.script).string();
    run.out = (fs::path(o.out) / c.slug).string();
    run.trials = o.trials;
    run.jobs = o.jobs;
    run.seed = o.seed;
    run.episodes = o.episodes;
    run.kernel = c.kernel;
    run.label = c.label;
    run.resume = o.resume;
    RunResult r;
    if (!train_with_progress(run, o.quiet, r)) {
      std::fprintf(stderr, "interrupted: continue with --resume\n");
      return false;
    }
    print_run_summary(r, run.out);
    plotted.push_back({c.label, run.out + "/curves.h5"});
    done.push_back({c, r.curves});
  }
  // Tables: the first and the last tenth of the episodes, mean and standard error over trials.
  const Curves& any = done.front().second;
  std::vector<std::string> cols = headline(any.headline_metrics);
  const std::size_t n = any.episodes(), tenth = std::max<std::size_t>(1, n / 10);
  std::ofstream md(fs::path(o.out) / "table.md"), csv(fs::path(o.out) / "table.csv");
  md << "| condition | trials |";
  csv << "condition,trials";
  for (const auto& col : cols) {
    md << " " << col << " first " << tenth << " | " << col << " last " << tenth << " |";
    csv << "," << col << "_first_mean," << col << "_first_se," << col << "_last_mean," << col << "_last_se";
  }
  md << "\n|---|---|";
  for (std::size_t i = 0; i < cols.size(); ++i) md << "---|---|";
  md << "\n";
  csv << "\n";
  char buf[128];
  for (const auto& [c, curves] : done) {
    md << "| " << c.label << " | " << curves.trials.size() << " |";
    csv << c.slug << "," << curves.trials.size();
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
  const std::string png = (fs::path(o.out) / "figure.png").string();
  if (plot_curves(plotted, png, o.name)) std::printf("plot: %s\n", png.c_str());
  return true;
}

}  // namespace fsrl::trainer::cli
