#include "report.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fsrl/error.h"
#include "fsrl/run/evaluate.h"
#include "fsrl/text.h"
#include "training_ui.h"

namespace fsrl::trainer::cli {
namespace {

namespace fs = std::filesystem;

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

// The trials: training's last tenth and, with validation, the validation starts' figures.
std::string trials_table(const RunResult& r) {
  const Curves& c = r.curves;
  const std::size_t n = c.episodes(), tail = std::max<std::size_t>(1, n / 10);
  const auto shown = headline(c.headline_metrics);
  const bool validated = !r.validation_score.empty();
  std::string h = "<table><tr><th>trial</th><th>seed</th>";
  for (const auto& s : shown) h += "<th>" + xml_text(s) + "<br>training, last " + std::to_string(tail) + "</th>";
  if (validated) {
    for (const auto& s : c.headline_metrics) h += "<th>" + xml_text(s) + "<br>validation, greedy</th>";
  }
  h += "<th></th></tr>\n";
  for (std::size_t t = 0; t < c.trials.size(); ++t) {
    h += "<tr><td>" + std::to_string(t + 1) + "</td><td>" + std::to_string(c.seeds[t]) + "</td>";
    for (const auto& s : shown) h += "<td>" + number(c.trial_mean(t, c.column(s), n - tail, n)) + "</td>";
    if (validated) {
      for (const double v : r.validation_headline[t]) h += "<td>" + number(v) + "</td>";
    }
    h += std::string("<td>") + (static_cast<int>(t) == r.best_trial ? "model.h5" : "") + "</td></tr>\n";
  }
  return h + "</table>\n";
}

std::string scenario_section(const RunOptions& o) {
  std::string h = "<h2>The scenario</h2>\n<p><code>" + xml_text(o.scenario) + "</code>";
  if (!o.kernel.empty()) h += ", kernel <code>" + xml_text(o.kernel) + "</code>";
  for (const auto& set : o.overrides) h += ", <code>--set " + xml_text(set) + "</code>";
  h += "</p>\n<pre>" + xml_text(shown_text(file_text(o.scenario), 200000)) + "</pre>\n";
  return h;
}

}  // namespace

std::string write_report(const RunOptions& o, const RunResult& r, const std::string& curves_png, int replays) {
  const std::string path = (fs::path(o.out) / "report.html").string();
  const std::string title = "fsrl-train: " + r.curves.label;
  std::string before = "<h1>" + xml_text(title) + "</h1>\n<p>" + std::to_string(r.curves.trials.size()) + " trials of " +
                       std::to_string(r.curves.episodes()) + " episodes";
  if (!r.curves.summary.empty()) before += " (" + xml_text(r.curves.summary) + ")";
  before += "; <code>model.h5</code> is trial " + std::to_string(r.best_trial + 1) + ".</p>\n<h2>Trials</h2>\n" +
            trials_table(r);
  if (!curves_png.empty() && fs::exists(curves_png)) {
    before += "<h2>Learning curves</h2>\n<img alt=\"learning curves\" src=\"data:image/png;base64," +
              base64(file_text(curves_png)) + "\">\n";
  }
  const std::string after = scenario_section(o);
  EvaluationOptions e;
  e.model = (fs::path(o.out) / "model.h5").string();
  e.scenario = o.scenario;
  e.overrides = o.overrides;
  e.limits = cli_limits();
  e.seed = o.validation_seed;
  e.episodes = replays;
  e.html = path;
  e.html_episodes = replays;
  e.html_title = title;
  e.html_before = before + "<h2>The picked model on the first " + std::to_string(replays) +
                  " validation starts (greedy, through the runtime)</h2>\n";
  e.html_after = after;
  try {
    evaluate(e);
    return path;
  } catch (const Error& error) {
    // An environment without replays (the Mountain Car): the page without the viewer.
    std::fprintf(stderr, "report: no 3-D replays (%s)\n", error.what());
    std::ofstream out(path);
    out << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << xml_text(title)
        << "</title>\n<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; style-src "
           "'unsafe-inline'; img-src data:\">\n<style>body { font: 14px/1.4 system-ui, sans-serif; max-width: 1100px; "
           "margin: 1em auto; } table { border-collapse: collapse; } td, th { border: 1px solid #ccc; padding: 3px 8px; "
           "text-align: right; } pre { background: #f6f6f6; padding: 0.8em; overflow-x: auto; } img { max-width: 100%; "
           "}</style></head>\n<body>\n"
        << before << "<p>No 3-D replays: " << xml_text(error.what()) << ".</p>\n" << after << "</body></html>\n";
    if (!out) throw Error(path + ": cannot write the report");
    return path;
  }
}

}  // namespace fsrl::trainer::cli
