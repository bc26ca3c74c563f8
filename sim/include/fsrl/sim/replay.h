#pragma once
/// @file
/// A 3-D replay of episodes as one self-contained HTML page: three.js (Debian's libjs-three,
/// bundled and compressed into this library at build time), the robot's bodies and the ball at
/// the world's own sample times (float32, exact: not re-simulated in the page), the field, the
/// goal, footprints and the ball's path; play, pause, scrub, speed, camera presets and orbit; a
/// panel with time, phase, the decision's command, each touch and the outcome. It opens offline
/// and makes no network request (docs/simulator.md, "3-D replays").
///
/// The page exposes `window.fsrlReplay` for tests: frame counts, the recorded positions of the
/// ball and each foot at a frame, seeking, and where the ball and the feet are drawn on screen.
///
/// Thread safety: a ReplayRecorder is used by one thread (its World's); replay_html is pure.
/// Not real-time.

#include <string>
#include <vector>

#include "fsrl/sim/world.h"

namespace fsrl::sim {

/// One sample of the world: the robot's bodies and the ball at `time` [s].
struct ReplayFrame {
  double time = 0;
  RobotFrames bodies;
  Vec3d ball;
};

/// A decision: from `time` on, the walk held `command` (SI units); `phase` counts from 1.
struct ReplayDecision {
  double time = 0;
  int phase = 0;
  WalkCommand command;
};

/// A foot meeting the ball: when, which foot, where the ball was.
struct ReplayTouch {
  double time = 0;
  Foot foot = Foot::kLeft;
  Vec3d ball;
};

struct ReplayEpisode {
  std::string title;    ///< e.g. "episode 3"
  std::string outcome;  ///< e.g. "goal; DistanceError 0.021, AngleError 0.113"
  std::vector<ReplayFrame> frames;  ///< in time order
  std::vector<ReplayDecision> decisions;
  std::vector<ReplayTouch> touches;
  double target_x = 0, target_y = 0;
};

/// Records an episode from a World's trace: call sample() from the trace callback (the bodies at
/// its observation's time: World::robot_frames(time)). Keeps the first sample `spacing` seconds
/// or more after the last one kept (so at most `spacing` plus the world's report interval apart),
/// and every sample while the ball moves with a foot's centre within `near` metres of it (each
/// push at the world's full rate), so a replay stays small.
class ReplayRecorder {
 public:
  explicit ReplayRecorder(double spacing = 0.02, double near = 0.2) : spacing_(spacing), near_(near) {}
  /// Starts a new episode at `start` (the observation reset() gave).
  void begin(const std::string& title, const World& world, const Observation& start);
  void sample(const World& world, const Observation& o);
  void decision(double time, int phase, const WalkCommand& command);
  void touch(double time, Foot foot, const Vec3d& ball);
  /// Ends the episode, its last sample kept whatever its spacing; the world is where the episode
  /// ended (after outcome(), if it ran).
  ReplayEpisode finish(const World& world, const std::string& outcome);
  bool recording() const { return !episode_.frames.empty(); }

 private:
  void keep(const World& world, const Observation& o);
  double spacing_, near_;
  ReplayEpisode episode_;
  Observation last_;  // the last sample seen
  bool last_kept_ = true;
};

struct ReplayPage {
  std::string title;
  FieldParams field;
  double goal_width = 1.5;
  double ball_radius = 0.05;
  std::vector<ReplayEpisode> episodes;  ///< selectable in the page; at least one
  /// HTML (trusted: the caller's own) before and after the viewer; either non-empty lays the page
  /// out as a document with the viewer in a box (train's report.html), else the viewer fills it.
  std::string before_html, after_html;
};

/// The HTML document. @throws fsrl::Error for a page without episodes or an episode without
/// frames.
std::string replay_html(const ReplayPage& page);

}  // namespace fsrl::sim
