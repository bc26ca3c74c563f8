#include "factorial.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <tuple>

#include "fsrl/error.h"
#include "paths.h"

namespace fsrl::trainer::cli {
namespace {

constexpr const char* kKernels[] = {"gaussian", "gaussian3sigma", "epanechnikov", "cosine", "triangular"};
constexpr double kRadii[] = {1.0, 1.5, 2.0};
constexpr const char* kNormalisations[] = {"normalised", "traces-unnormalised", "unnormalised"};

// Short (names, tables) or exact (the overrides: sigma = r / 3 as the double it is).
std::string number(double v, bool exact = false) {
  char buf[32];
  std::snprintf(buf, sizeof buf, exact ? "%.17g" : "%g", v);
  return buf;
}

// A figure of a cell: mean and standard error over its trials.
struct Figure {
  double mean = NAN, se = NAN;
};

Figure of(const std::vector<double>& v) {
  Figure f;
  const double n = static_cast<double>(v.size());
  if (v.empty()) return f;
  double sum = 0, sq = 0;
  for (double x : v) sum += x;
  f.mean = sum / n;
  for (double x : v) sq += (x - f.mean) * (x - f.mean);
  f.se = v.size() > 1 ? std::sqrt(sq / (n - 1) / n) : 0;
  return f;
}

// The figures the factorial reports per cell, in the order of factorial.csv's columns.
constexpr const char* kFigures[] = {"held_out_goal",       "held_out_distance_error", "held_out_angle_error",
                                    "final_distance_error", "final_angle_error",       "final_goal",
                                    "auc_distance_error",   "auc_angle_error",         "auc_goal"};
constexpr std::size_t kNumFigures = std::size(kFigures);
// Lower is better for all but the goal rates.
bool higher_is_better(std::size_t k) { return k == 0 || k == 5 || k == 8; }

std::array<Figure, kNumFigures> figures_of(const CellResult& c) {
  std::array<Figure, kNumFigures> f;
  if (!c.diverged.empty()) return f;  // NaN: no figure
  for (std::size_t k = 0; k < 3; ++k) {
    std::vector<double> v;
    for (const auto& row : c.held_out) v.push_back(row[k]);
    f[k] = of(v);
  }
  const Curves& cu = c.curves;
  const std::size_t n = cu.episodes(), tenth = std::max<std::size_t>(1, n / 10);
  const char* columns[] = {"distance_error", "angle_error", "goal"};
  for (std::size_t k = 0; k < 3; ++k) {
    const int col = cu.column(columns[k]);
    if (col < 0) throw Error(std::string("figure5-factorial: the curves have no column ") + columns[k]);
    f[3 + k] = {cu.mean(col, n - tenth, n), cu.standard_error(col, n - tenth, n)};
    // The area under the learning curve, per episode: the mean over every episode of training.
    f[6 + k] = {cu.mean(col, 0, n), cu.standard_error(col, 0, n)};
  }
  return f;
}

std::string cell_text(const Figure& f, bool percent) {
  char buf[64];
  if (percent) {
    std::snprintf(buf, sizeof buf, "%.1f +- %.1f %%", 100 * f.mean, 100 * f.se);
  } else {
    std::snprintf(buf, sizeof buf, "%.3f +- %.3f", f.mean, f.se);
  }
  return buf;
}

// The cells of one step-size choice (the scenario's, or each cell's best), keyed by
// kernel, radius, normalisation.
using Key = std::tuple<std::string, double, std::string>;
Key key_of(const FactorialCell& c) { return {c.kernel, c.radius, c.normalisation}; }

void write_table(std::ofstream& md, const std::map<Key, const CellResult*>& cells, bool with_alpha) {
  md << "| kernel | radius | normalisation |" << (with_alpha ? " alpha |" : "")
     << " held-out goal rate | held-out DistanceError | held-out AngleError | DistanceError, last tenth |"
        " AngleError, last tenth | area: DistanceError | area: AngleError | area: goal rate |\n|---|---|---|"
     << (with_alpha ? "---|" : "") << "---|---|---|---|---|---|---|---|\n";
  for (const auto& [key, c] : cells) {
    const auto f = figures_of(*c);
    md << "| " << c->cell.kernel << " | " << number(c->cell.radius) << " | " << c->cell.normalisation << " |";
    if (with_alpha) md << " " << number(c->cell.alpha) << " |";
    if (!c->diverged.empty()) {
      md << " diverged | | | | | | | |\n";
      continue;
    }
    for (std::size_t k : {0, 1, 2, 3, 4, 6, 7, 8}) md << " " << cell_text(f[k], k == 0 || k == 8) << " |";
    md << "\n";
  }
}

// Every cell where cosine or Epanechnikov beats a Gaussian RBF beyond two standard errors (of
// the difference): against the Gaussian RBF of the same radius and normalisation, and against
// the paper's (radius 1.5, normalised).
void write_wins(std::ofstream& md, const std::map<Key, const CellResult*>& cells) {
  int wins = 0;
  const Key paper{"gaussian", 1.5, "normalised"};
  for (const auto& [key, c] : cells) {
    if (c->cell.kernel != "cosine" && c->cell.kernel != "epanechnikov") continue;
    const auto f = figures_of(*c);
    const Key same{"gaussian", c->cell.radius, c->cell.normalisation};
    for (const auto& [against, name] : {std::pair{same, "the Gaussian RBF of the same radius and normalisation"},
                                        std::pair{paper, "the paper's Gaussian RBF (radius 1.5, normalised)"}}) {
      const auto it = cells.find(against);
      if (it == cells.end()) continue;
      const auto g = figures_of(*it->second);
      for (std::size_t k = 0; k < kNumFigures; ++k) {
        const double diff = higher_is_better(k) ? f[k].mean - g[k].mean : g[k].mean - f[k].mean;
        const double se = std::hypot(f[k].se, g[k].se);
        if (!(diff > 2 * se)) continue;
        char buf[256];
        std::snprintf(buf, sizeof buf, "- %s, radius %s, %s: %s %.4g against %.4g (%.1f standard errors), beating %s\n",
                      c->cell.kernel.c_str(), number(c->cell.radius).c_str(), c->cell.normalisation.c_str(),
                      kFigures[k], f[k].mean, g[k].mean, diff / se, name);
        md << buf;
        ++wins;
      }
    }
  }
  if (wins == 0) md << "- none\n";
}

}  // namespace

std::string FactorialCell::slug() const {
  std::string s = kernel + "-r" + number(radius) + "-" + normalisation;
  if (alpha > 0) s += "-a" + number(alpha);
  return s;
}

std::vector<std::string> FactorialCell::overrides() const {
  std::vector<std::string> o = {"basis.width=" + number(2 * radius, true), "basis.sigma=" + number(radius / 3, true),
                                std::string("basis.normalised=") + (normalisation == "unnormalised" ? "false" : "true"),
                                std::string("learning.trace_features=") +
                                    (normalisation == "traces-unnormalised" ? "unnormalised" : "as_q")};
  if (alpha > 0) o.push_back("learning.alpha=" + number(alpha, true));
  return o;
}

std::vector<FactorialCell> factorial_cells(const std::vector<double>& alphas) {
  std::vector<FactorialCell> cells;
  std::vector<double> steps = {0};
  steps.insert(steps.end(), alphas.begin(), alphas.end());
  for (const char* n : kNormalisations) {
    for (double r : kRadii) {
      for (const char* k : kKernels) {
        for (double a : steps) cells.push_back({k, r, n, a});
      }
    }
  }
  return cells;
}

void write_factorial(const std::string& out, const std::string& title, const std::vector<CellResult>& cells) {
  namespace fs = std::filesystem;
  std::ofstream csv(fs::path(out) / "factorial.csv");
  csv << "kernel,radius,normalisation,alpha,trials,diverged";
  for (const char* f : kFigures) csv << "," << f << "_mean," << f << "_se";
  csv << "\n";
  // Per (kernel, radius, normalisation): the cell at the scenario's step size (alpha 0, or the
  // only one), and the cell whose training area (DistanceError + AngleError) is lowest.
  std::map<Key, const CellResult*> fixed, best;
  std::map<Key, int> steps;
  for (const CellResult& c : cells) {
    const auto f = figures_of(c);
    csv << c.cell.kernel << "," << number(c.cell.radius) << "," << c.cell.normalisation << "," << number(c.cell.alpha)
        << "," << c.curves.trials.size() << "," << (c.diverged.empty() ? 0 : 1);
    for (const Figure& x : f) csv << "," << number(x.mean) << "," << number(x.se);
    csv << "\n";
    const Key key = key_of(c.cell);
    ++steps[key];
    if (c.cell.alpha == 0) fixed[key] = &c;
    const auto it = best.find(key);
    if (it == best.end()) {
      best[key] = &c;
    } else if (c.diverged.empty()) {
      const auto b = figures_of(*it->second);
      if (!it->second->diverged.empty() || f[6].mean + f[7].mean < b[6].mean + b[7].mean) it->second = &c;
    }
  }
  csv.close();
  const bool grid = !steps.empty() && steps.begin()->second > 1;
  std::ofstream md(fs::path(out) / "factorial.md");
  md << title << "\n\nMean +- standard error over trials. Held-out: every trial's model greedily on the held-out "
        "starts. Last tenth: of training. Area: the mean over every episode of training (the area under the learning "
        "curve per episode; lower errors and a higher goal rate learn faster). Diverged: a trial's TD error became "
        "infinite (the step size is too large for the cell's features).\n\n";
  if (!fixed.empty()) {
    md << "## At the scenario's step size\n\n";
    write_table(md, fixed, false);
    md << "\nWhere cosine or Epanechnikov beats a Gaussian RBF beyond two standard errors:\n\n";
    write_wins(md, fixed);
  }
  if (grid) {
    md << "\n## At each cell's best step size (the lowest training area of DistanceError + AngleError)\n\n";
    write_table(md, best, true);
    md << "\nWhere cosine or Epanechnikov beats a Gaussian RBF beyond two standard errors:\n\n";
    write_wins(md, best);
  }
  md.close();
  std::printf("\n%s/factorial.md:\n", out.c_str());
  std::ifstream in(fs::path(out) / "factorial.md");
  std::printf("%s", std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()).c_str());
  const std::string png = (fs::path(out) / "factorial.png").string();
  if (run_plot_script("plot_factorial.py", {"--title", title, "-o", png, (fs::path(out) / "factorial.csv").string()})) {
    std::printf("plot: %s\n", png.c_str());
  }
}

}  // namespace fsrl::trainer::cli
