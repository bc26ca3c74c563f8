#pragma once
/// @file
/// Pictures of episodes (the kick: top-down SVG, sim/top_down_svg.h; 3-D replays, sim/replay.h),
/// for evaluate's --svg, --gallery and --html: an optional part of an environment
/// (Environment::drawing). While recording, each
/// episode is recorded from its reset; the pictures draw the last one.
/// Thread safety: that of its environment. Not real-time.

#include <string>
#include <vector>

#include "fsrl/learning/environment.h"

namespace fsrl::trainer {

class EpisodeDrawing {
 public:
  virtual ~EpisodeDrawing() = default;
  virtual void set_recording(bool on) = 0;
  /// The last recorded episode as SVG, titled `title`; "" if nothing was recorded.
  virtual std::string picture(const std::string& title) const = 0;
  /// True if the episode that just ended is one to show (the kick: the ball was touched), and
  /// what makes it so, for the picture's title ("with a touch").
  virtual bool notable() const { return false; }
  virtual const char* notable_name() const { return "notable"; }
  /// After a step while recording: `label` non-empty shades the step's stretch of the picture
  /// under that name (a scenario's fault state: Scenario::highlight); empty shades nothing.
  virtual void highlight(const std::string& label) { (void)label; }
  /// Galleries: the last recorded episode as a thumbnail, every episode in the same frame and
  /// scale so that episodes and models compare at a glance; "" if none.
  virtual std::string thumbnail(const std::string& title) const = 0;
  /// Where the episode that just ended started, in the pictures' frame, and how it went.
  struct StartMark {
    double x = 0, y = 0;
    int outcome = 0;  ///< 0 failed, 1 notable, 2 succeeded
  };
  virtual StartMark start_mark() const = 0;
  /// A map of where episodes started and how they went, as SVG.
  virtual std::string start_map(const std::vector<StartMark>& marks, const std::string& title) const = 0;
  /// 3-D replays (evaluate --html): keeps the last recorded episode for a page, titled; false if
  /// this environment has none.
  virtual bool keep_replay(const std::string& title) { (void)title; return false; }
  /// The page of the replays kept, titled (one self-contained HTML file), and forgets them;
  /// "" if none were kept. `before_html` and `after_html`: trusted HTML around the viewer (a
  /// report), else the viewer fills the page.
  virtual std::string replay_page(const std::string& title, const std::string& before_html = {},
                                  const std::string& after_html = {}) {
    (void)title, (void)before_html, (void)after_html;
    return {};
  }
};

}  // namespace fsrl::trainer
