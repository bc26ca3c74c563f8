#include "fsrl/run/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "fsrl/error.h"
#include "fsrl/policy.h"
#include "fsrl/text.h"
#include "fsrl/learning/choosers.h"
#include "fsrl/learning/environment.h"
#include "fsrl/learning/episode.h"
#include "fsrl/learning/rng.h"
#include "fsrl/scenario/scenario.h"

namespace fsrl::trainer {
namespace {

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

// The commands' ranges (SI) from the scenario's action values, in the environment's order.
std::vector<CommandRange> command_ranges(const Environment& env, const ScenarioSpec& spec) {
  std::vector<CommandRange> ranges;
  for (const OutputSpec& out : env.outputs()) {
    const auto a = std::find_if(spec.actions.begin(), spec.actions.end(),
                                [&](const ActionDim& d) { return d.name == out.name; });
    if (a == spec.actions.end()) throw Error("the scenario sets no '" + out.name + "' command");
    const auto [lo, hi] = std::minmax_element(a->values.begin(), a->values.end());
    ranges.push_back({*lo * a->to_si, *hi * a->to_si});
  }
  return ranges;
}

// The width and height attributes of an SVG document's root.
std::pair<double, double> svg_size(const std::string& svg) {
  auto attribute = [&](const char* name) {
    const std::size_t at = svg.find(name);
    return at == std::string::npos ? 0.0 : std::atof(svg.c_str() + at + std::strlen(name));
  };
  return {attribute(" width='"), attribute(" height='")};
}

// One SVG: a title, the thumbnails in rows of four, the map below. Each part keeps its own
// document (nested svg elements placed with x and y).
std::string gallery_svg(const std::string& title, const std::vector<std::string>& thumbnails,
                        const std::string& map) {
  constexpr int kColumns = 4;
  constexpr double kGap = 6, kTop = 30;
  const auto [tw, th] = thumbnails.empty() ? std::pair<double, double>{0, 0} : svg_size(thumbnails.front());
  const auto [mw, mh] = svg_size(map);
  const auto rows = static_cast<double>((thumbnails.size() + kColumns - 1) / kColumns);
  const double width = std::max(kColumns * (tw + kGap) + kGap, mw + 2 * kGap);
  const double map_y = kTop + rows * (th + kGap) + kGap;
  std::ostringstream out;
  out << "<svg xmlns='http://www.w3.org/2000/svg' width='" << width << "' height='" << map_y + mh + kGap
      << "'>\n<rect width='100%' height='100%' fill='#103d12'/>\n"
      << "<text x='" << kGap << "' y='20' font-family='sans-serif' font-size='16' fill='white'>"
      << xml_text(title) << "</text>\n";
  auto place = [&](const std::string& svg, double x, double y) {
    const std::string root = "<svg xmlns='http://www.w3.org/2000/svg'";
    if (svg.compare(0, root.size(), root) != 0) return;
    out << "<svg x='" << x << "' y='" << y << "'" << svg.substr(root.size());
  };
  for (std::size_t i = 0; i < thumbnails.size(); ++i) {
    place(thumbnails[i], kGap + static_cast<double>(i % kColumns) * (tw + kGap),
          kTop + static_cast<double>(i / kColumns) * (th + kGap));
  }
  place(map, kGap, map_y);
  out << "</svg>\n";
  return out.str();
}

}  // namespace

double EvaluationResult::mean_of(const std::string& name) const {
  const auto at = std::find(metrics.begin(), metrics.end(), name);
  if (at == metrics.end()) throw Error("the evaluation has no metric '" + name + "'");
  return mean[static_cast<std::size_t>(at - metrics.begin())];
}

Rank rank_of(const std::string& success_metric, const std::vector<std::string>& score_metrics,
             const std::function<double(const std::string&)>& value) {
  Rank r;
  if (!success_metric.empty()) r.success = value(success_metric);
  for (const auto& m : score_metrics) r.score += value(m);
  if (score_metrics.empty()) r.score = -value("return");
  return r;
}

bool outranks(const Rank& a, const Rank& b) {
  return a.success > b.success || (a.success == b.success && a.score < b.score);
}

EvaluationResult evaluate(const EvaluationOptions& o) {
  auto scenario = Scenario::load(o.scenario, o.limits);
  auto env = make_environment(scenario->spec().environment, scenario->spec().decision_period);
  scenario->bind(*env);
  const ScenarioSpec& spec = scenario->spec();
  std::unique_ptr<Chooser> chooser;
  PolicyChooser* greedy = nullptr;
  Rng start_rng(derive_seed(o.seed, 100)), action_rng(derive_seed(o.seed, 101));
  if (o.random_policy) {
    chooser = std::make_unique<RandomChooser>(spec.actions, action_rng);
  } else if (!o.oracle) {
    auto policy = Policy::load(o.model);
    const auto& dims = policy->model().state;
    bool same = dims.size() == spec.state.size();
    for (std::size_t i = 0; same && i < dims.size(); ++i) same = dims[i].name == spec.state[i].name;
    if (!same) {
      auto names = [](const std::vector<StateDim>& d) {
        std::string s;
        for (const auto& x : d) s += (s.empty() ? "" : ", ") + x.name;
        return s;
      };
      throw Error(o.model + ": its state (" + names(dims) + ") is not the scenario's (" +
                  names(spec.state) + ")");
    }
    auto p = std::make_unique<PolicyChooser>(std::move(policy), *env);
    greedy = p.get();
    chooser = std::move(p);
  }
  const std::vector<CommandRange> ranges = o.oracle ? command_ranges(*env, spec) : std::vector<CommandRange>{};
  if (o.oracle && !env->oracle(0, ranges)) {
    throw Error("the environment '" + spec.environment + "' has no oracle");
  }
  const std::string who = o.random_policy ? std::string("random policy") : o.oracle ? std::string("oracle") : o.model;

  EvaluationResult r;
  r.metrics = {"return", "decisions"};
  for (const auto& m : env->metric_names()) r.metrics.push_back(m);
  std::vector<double> metrics(env->metric_names().size());
  // The picture: the first notable episode (the kick: with a touch), else the first.
  const bool want_picture = !o.svg.empty() && env->can_draw();
  std::string picture;
  bool drawn_notable = false;
  const bool want_gallery = !o.gallery.empty();
  if (want_gallery && !env->can_draw()) {
    throw Error("the environment '" + spec.environment + "' draws no episodes: no gallery");
  }
  std::vector<std::string> thumbnails;
  std::vector<Environment::StartMark> marks;
  // One episode from `rng` with `c`: its row (return, decisions, metrics).
  auto run = [&](Chooser& c, Rng& rng) {
    const EpisodeResult e = run_episode(*scenario, *env, c, rng, spec.state.size());
    env->metrics(metrics);
    std::vector<double> row = {e.ret, static_cast<double>(e.decisions)};
    row.insert(row.end(), metrics.begin(), metrics.end());
    r.decisions += e.decisions;
    return row;
  };
  for (int ep = 0; ep < o.episodes; ++ep) {
    const bool draw = want_picture && !drawn_notable;
    const bool thumb = want_gallery && ep < o.gallery_episodes;
    std::vector<double> row;
    if (o.oracle) {
      // Every candidate from the same start; the best one's row, and its picture.
      const Rng start = start_rng;
      int best = -1;
      Rank best_rank;
      env->set_recording(false);
      for (int i = 0;; ++i) {
        const auto candidate = env->oracle(i, ranges);
        if (!candidate) break;
        Rng rng = start;
        std::vector<double> candidate_row = run(*candidate, rng);
        start_rng = rng;
        const Rank candidate_rank = rank_of(env->success_metric(), env->score_metrics(), [&](const std::string& name) {
          return candidate_row[static_cast<std::size_t>(std::find(r.metrics.begin(), r.metrics.end(), name) - r.metrics.begin())];
        });
        if (best < 0 || outranks(candidate_rank, best_rank)) {
          best_rank = candidate_rank;
          best = i;
          row = std::move(candidate_row);
        }
      }
      if (draw || thumb || want_gallery) {  // the pick again, for its picture and start
        env->set_recording(draw || thumb);
        Rng rng = start;
        run(*env->oracle(best, ranges), rng);
      }
    } else {
      env->set_recording(draw || thumb);
      row = run(*chooser, start_rng);
    }
    if (thumb) thumbnails.push_back(env->thumbnail("episode " + std::to_string(ep + 1)));
    if (want_gallery) marks.push_back(env->start_mark());
    if (draw) {
      drawn_notable = env->notable();
      if (ep == 0 || drawn_notable) {
        picture = env->picture(who + ", episode " + std::to_string(ep + 1) +
                               (drawn_notable ? std::string(" (the first ") + env->notable_name() + ")" : ""));
      }
    }
    r.rows.push_back(row);
  }
  const std::size_t n = r.rows.size();
  for (std::size_t c = 0; c < r.metrics.size(); ++c) {
    double sum = 0, sq = 0;
    for (const auto& row : r.rows) sum += row[c];
    const double mean = sum / static_cast<double>(n);
    for (const auto& row : r.rows) sq += (row[c] - mean) * (row[c] - mean);
    r.mean.push_back(mean);
    r.standard_error.push_back(n > 1 ? std::sqrt(sq / static_cast<double>(n - 1) / static_cast<double>(n)) : 0);
  }
  if (greedy) {
    r.decide_ns_median = percentile(greedy->latencies_ns(), 0.5);
    r.decide_ns_p99 = percentile(greedy->latencies_ns(), 0.99);
  }
  if (want_picture) {
    std::ofstream out(o.svg);
    out << picture;
    if (!out) throw Error(o.svg + ": cannot write the picture");
  }
  if (want_gallery) {
    std::ofstream out(o.gallery);
    out << gallery_svg(who + ", " + std::to_string(o.episodes) + " episodes of " + spec.name +
                           " (seed " + std::to_string(o.seed) + ")",
                       thumbnails, env->start_map(marks, "where the " + std::to_string(marks.size()) +
                                                             " episodes started, and how they went"));
    if (!out) throw Error(o.gallery + ": cannot write the gallery");
  }
  return r;
}

}  // namespace fsrl::trainer
