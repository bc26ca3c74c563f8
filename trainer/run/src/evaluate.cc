#include "fsrl/run/evaluate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include "fsrl/error.h"
#include "fsrl/policy.h"
#include "fsrl/text.h"
#include "fsrl/learning/choosers.h"
#include "fsrl/learning/drawing.h"
#include "fsrl/learning/environment.h"
#include "fsrl/learning/metrics.h"
#include "fsrl/learning/oracle.h"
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


// The chooser of a model through the runtime (its latencies kept: `greedy`), or of a random
// policy; none for the oracle.
std::unique_ptr<Chooser> make_chooser(const EvaluationOptions& o, const ScenarioSpec& spec, Environment& env,
                                      Rng& action_rng, PolicyChooser*& greedy) {
  if (o.random_policy) return std::make_unique<RandomChooser>(spec.actions, action_rng);
  if (o.oracle) return nullptr;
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
    throw Error(o.model + ": its state (" + names(dims) + ") is not the scenario's (" + names(spec.state) + ")");
  }
  auto p = std::make_unique<PolicyChooser>(std::move(policy), env);
  greedy = p.get();
  return p;
}

// The pictures of an evaluation: the first notable episode (the kick: with a touch), else the
// first, and a gallery of the first episodes with the map of every start.
class Pictures {
 public:
  Pictures(const EvaluationOptions& o, Environment& env, const std::string& environment)
      : o_(o), drawing_(env.drawing()), want_picture_(!o.svg.empty()),
        want_gallery_(!o.gallery.empty()), want_html_(!o.html.empty()) {
    if (!o.svg.empty() && !drawing_) {
      throw Error("the environment '" + environment + "' draws no episodes: no picture");
    }
    if (want_gallery_ && !drawing_) {
      throw Error("the environment '" + environment + "' draws no episodes: no gallery");
    }
    if (want_html_ && !drawing_) {
      throw Error("the environment '" + environment + "' draws no episodes: no 3-D replay");
    }
  }
  bool gallery() const { return want_gallery_; }
  // Whether episode `ep` is to be recorded.
  bool records(int ep) const {
    return (want_picture_ && !drawn_notable_) || (want_gallery_ && ep < o_.gallery_episodes) ||
           (want_html_ && ep < o_.html_episodes);
  }
  void set_recording(bool on) {
    recording_ = on;
    if (drawing_) drawing_->set_recording(on);
  }
  // After each step: shades what the scenario highlights, while recording.
  void after_step(Scenario& scenario) {
    if (recording_ && drawing_ && scenario.has_highlight()) drawing_->highlight(scenario.highlight());
  }
  // After episode `ep` (recorded if records(ep)); `outcome` ends the picture's title.
  void take(int ep, const std::string& who, const std::string& outcome) {
    if (want_html_ && ep < o_.html_episodes && !drawing_->keep_replay("episode " + std::to_string(ep + 1))) {
      throw Error("this environment has no 3-D replays");
    }
    if (want_gallery_ && ep < o_.gallery_episodes) thumbnails_.push_back(drawing_->thumbnail("episode " + std::to_string(ep + 1)));
    if (want_gallery_) marks_.push_back(drawing_->start_mark());
    if (want_picture_ && !drawn_notable_) {
      drawn_notable_ = drawing_->notable();
      if (ep == 0 || drawn_notable_) {
        picture_ = drawing_->picture(who + ", episode " + std::to_string(ep + 1) +
                                     (drawn_notable_ ? std::string(" (the first ") + drawing_->notable_name() + ")" : "") +
                                     outcome);
      }
    }
  }
  void write(const std::string& who, const std::string& scenario_name) {
    if (want_html_) {
      std::ofstream out(o_.html);
      out << drawing_->replay_page(!o_.html_title.empty() ? o_.html_title
                                                          : who + ", " + scenario_name + " (seed " + std::to_string(o_.seed) + ")",
                                   o_.html_before, o_.html_after);
      if (!out) throw Error(o_.html + ": cannot write the replay");
    }
    if (want_picture_) {
      std::ofstream out(o_.svg);
      out << picture_;
      if (!out) throw Error(o_.svg + ": cannot write the picture");
    }
    if (want_gallery_) {
      std::ofstream out(o_.gallery);
      out << gallery_svg(who + ", " + std::to_string(o_.episodes) + " episodes of " + scenario_name + " (seed " +
                             std::to_string(o_.seed) + ")",
                         thumbnails_, drawing_->start_map(marks_, "where the " + std::to_string(marks_.size()) +
                                                                      " episodes started, and how they went"));
      if (!out) throw Error(o_.gallery + ": cannot write the gallery");
    }
  }

 private:
  const EvaluationOptions& o_;
  EpisodeDrawing* drawing_;
  bool want_picture_, want_gallery_, want_html_;
  bool drawn_notable_ = false, recording_ = false;
  std::string picture_;
  std::vector<std::string> thumbnails_;
  std::vector<EpisodeDrawing::StartMark> marks_;
};

// The mean and standard error of each column of `r.rows`.
void summarise(EvaluationResult& r) {
  const std::size_t n = r.rows.size();
  for (std::size_t c = 0; c < r.metrics.size(); ++c) {
    double sum = 0, sq = 0;
    for (const auto& row : r.rows) sum += row[c];
    const double mean = sum / static_cast<double>(n);
    for (const auto& row : r.rows) sq += (row[c] - mean) * (row[c] - mean);
    r.mean.push_back(mean);
    r.standard_error.push_back(n > 1 ? std::sqrt(sq / static_cast<double>(n - 1) / static_cast<double>(n)) : 0);
  }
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
  auto scenario = Scenario::load(o.scenario, o.limits, o.overrides);
  auto env = make_environment(scenario->spec().environment, scenario->spec().environment_options());
  scenario->bind(*env);
  const ScenarioSpec& spec = scenario->spec();
  const JoinedMetrics metrics(metrics_of(*env), scenario->episode_metrics());
  Rng start_rng(derive_seed(o.seed, 100)), action_rng(derive_seed(o.seed, 101));
  PolicyChooser* greedy = nullptr;
  const std::unique_ptr<Chooser> chooser = make_chooser(o, spec, *env, action_rng, greedy);
  // The scenario's own oracle, where it defines one, else the environment's.
  const Oracle* oracle = !o.oracle ? nullptr : scenario->oracle() ? scenario->oracle() : env->oracle();
  const std::vector<CommandRange> ranges = o.oracle ? command_ranges(*env, spec) : std::vector<CommandRange>{};
  if (o.oracle && (!oracle || !oracle->candidate(0, ranges))) {
    throw Error("the environment '" + spec.environment + "' has no oracle, and " + spec.file +
                " defines none (function oracle(obs, event))");
  }
  const std::string who = o.random_policy ? std::string("random policy") : o.oracle ? std::string("oracle") : o.model;
  Pictures pictures(o, *env, spec.environment);

  EvaluationResult r;
  r.headline_metrics = metrics.headline_metrics();
  r.metrics = {"return", "decisions"};
  for (const auto& m : metrics.metric_names()) r.metrics.push_back(m);
  std::vector<double> values(r.metrics.size() - 2);
  // ": fitness 9.62, speed 80.8 %, ..." of a row: its headline metrics, in their units.
  auto headline_of = [&](const std::vector<double>& row) {
    std::string s;
    for (const std::string& name : r.headline_metrics) {
      const auto at = std::find(r.metrics.begin(), r.metrics.end(), name);
      if (at == r.metrics.end()) continue;
      const auto declared = std::find_if(spec.metrics.begin(), spec.metrics.end(),
                                         [&](const MetricSpec& m) { return m.name == name; });
      char value[64];
      std::snprintf(value, sizeof value, "%.3g", row[static_cast<std::size_t>(at - r.metrics.begin())]);
      s += (s.empty() ? ": " : ", ") + name + " " + value +
           (declared != spec.metrics.end() && !declared->unit.empty() ? " " + declared->unit : "");
    }
    return s;
  };
  EpisodeHooks hooks;
  hooks.after_step = [&] { pictures.after_step(*scenario); };
  // One episode from `rng` with `c`: its row (return, decisions, metrics).
  auto run = [&](Chooser& c, Rng& rng) {
    const EpisodeResult e = run_episode(*scenario, *env, c, rng, spec.state.size(), hooks);
    metrics.metrics(values);
    std::vector<double> row = {e.ret, static_cast<double>(e.decisions)};
    row.insert(row.end(), values.begin(), values.end());
    r.decisions += e.decisions;
    return row;
  };
  // The oracle: every candidate from the same start; the best one's row (success first, then
  // the lowest score metrics), and the best one again, recorded, for the pictures.
  auto oracle_episode = [&](bool record) {
    const Rng start = start_rng;
    int best = -1;
    Rank best_rank;
    std::vector<double> best_row;
    pictures.set_recording(false);
    for (int i = 0;; ++i) {
      const auto candidate = oracle->candidate(i, ranges);
      if (!candidate) break;
      Rng rng = start;
      std::vector<double> row = run(*candidate, rng);
      start_rng = rng;
      const Rank rank = rank_of(metrics.success_metric(), metrics.score_metrics(), [&](const std::string& name) {
        return row[static_cast<std::size_t>(std::find(r.metrics.begin(), r.metrics.end(), name) - r.metrics.begin())];
      });
      if (best < 0 || outranks(rank, best_rank)) {
        best_rank = rank;
        best = i;
        best_row = std::move(row);
      }
    }
    if (record || pictures.gallery()) {  // the gallery's map needs every start
      pictures.set_recording(record);
      Rng rng = start;
      run(*oracle->candidate(best, ranges), rng);
    }
    return best_row;
  };
  for (int ep = 0; ep < o.episodes; ++ep) {
    const bool record = pictures.records(ep);
    if (oracle) {
      r.rows.push_back(oracle_episode(record));
    } else {
      pictures.set_recording(record);
      r.rows.push_back(run(*chooser, start_rng));
    }
    pictures.take(ep, who, headline_of(r.rows.back()));
  }
  summarise(r);
  if (greedy) {
    r.decide_ns_median = percentile(greedy->latencies_ns(), 0.5);
    r.decide_ns_p99 = percentile(greedy->latencies_ns(), 0.99);
  }
  pictures.write(who, spec.name);
  return r;
}

}  // namespace fsrl::trainer
