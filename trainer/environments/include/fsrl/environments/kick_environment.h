#pragma once
/// @file
/// The in-walk kick environment over sim::World. Outputs vx, vy (mm/s or m/s) and vtheta
/// (deg/s or rad/s). An episode ends at the first touch (the ball's outcome is computed then,
/// and given to reward() as event.psi_error, event.alpha_error, event.rest, ...) or at the
/// world's timeout; everything else (off the field, stepping on the ball) is the script's call.
///
/// The same world plays on as `soccer_field` (KickRules::kPlayOn): a touch ends nothing, the
/// ball rolls on and the robot may push it again and again; every touch (event.touched with
/// event.foot, obs.touches counting them), the ball at rest, the robot or the ball off the
/// field, a foot on the ball and the time are events, and the episode ends when the scenario's
/// terminal says so or at its time limit (event.timeout: the environment's own end), the
/// world's 200 s or less where the start (what reset returns) gives `time_limit` in seconds.
/// Metrics: touches, ball_travel (from the start, m), sim_time. No oracle.
///
/// Decision timing: once per gait half-step (period 0), or every `period` seconds. With a fixed
/// period the walk engine still reads the command once per phase: a phase starting at time T
/// holds the last decision made at or before T (the Markov violation the paper points out);
/// the observations of decisions inside a phase are taken while the phase is simulated.
/// Playing on with a period, a decision's events are those since the decision before: a touch
/// reaches the first decision at or after its contact time, a phase's other events (a foot on
/// the ball, the ball at rest, off the field) the first decision at or after the phase's end;
/// none is lost or repeated (obs.touches counts the phases with a touch).

#include <deque>
#include <functional>

#include "fsrl/sim/replay.h"
#include "fsrl/sim/top_down_svg.h"
#include "fsrl/sim/world.h"
#include "fsrl/learning/drawing.h"
#include "fsrl/learning/environment.h"
#include "fsrl/learning/metrics.h"
#include "fsrl/learning/oracle.h"
#include "fsrl/environments/kick_metrics.h"

namespace fsrl::trainer {

/// What ends an episode in the kick world: the first touch (the kick), or nothing (play on).
enum class KickRules { kEndAtFirstTouch, kPlayOn };

/// The soccer field's world: the kick's, its ball integrated by its own equations on the fast
/// path (sim::WorldParams::BallIntegrator::kOwnEquations: a dribble's many touches at about a
/// fortieth of Simbody's cost).
sim::WorldParams soccer_field_params();

class KickEnvironment final : public Environment,
                              public EpisodeMetrics,
                              public EpisodeDrawing,
                              public Oracle {
 public:
  explicit KickEnvironment(double decision_period, const sim::WorldParams& params = {},
                           KickRules rules = KickRules::kEndAtFirstTouch);
  const std::vector<OutputSpec>& outputs() const override { return outputs_; }
  void describe(RecordWriter& world) const override;
  void reset(RecordReader& start) override;
  void step(std::span<const double> command) override;
  void observe(RecordWriter& obs) const override;
  void events(RecordWriter& event) const override;
  bool ended() const override { return over_; }
  const EpisodeMetrics* episode_metrics() const override { return this; }
  EpisodeDrawing* drawing() override { return this; }
  const Oracle* oracle() const override { return play_on() ? nullptr : this; }

  /// Metrics: the paper's errors, the touch, the goal, the simulated time (kick_metrics.h);
  /// playing on: the touches, the ball's travel, the simulated time.
  std::vector<std::string> metric_names() const override;
  void metrics(std::span<double> out) const override;
  /// The paper's errors rank trials and head tables, with the goal rate (playing on: the
  /// return ranks; the touches and the ball's travel head).
  std::vector<std::string> score_metrics() const override {
    return play_on() ? std::vector<std::string>{} : std::vector<std::string>{"distance_error", "angle_error"};
  }
  std::vector<std::string> headline_metrics() const override {
    return play_on() ? std::vector<std::string>{"touches", "ball_travel"}
                     : std::vector<std::string>{"distance_error", "angle_error", "goal"};
  }

  /// Pictures: the episode's report-interval observations, drawn top-down (sim/top_down_svg.h);
  /// notable: the ball was touched.
  void set_recording(bool on) override;
  std::string picture(const std::string& title) const override;
  bool notable() const override { return play_on() ? touches_ > 0 : metrics_.touched; }
  const char* notable_name() const override { return "with a touch"; }
  /// Shades the last step's stretch (its phase) of the recorded episode.
  void highlight(const std::string& label) override;
  /// Thumbnails: the field from behind the goal to past the starts (x -0.5 to 2.7 m, y -1.2 to
  /// 1.2 m) at 100 pixels per metre; the start map: the robot's start, white for a goal, orange
  /// for a touch without one, red for no touch.
  std::string thumbnail(const std::string& title) const override;
  StartMark start_mark() const override;
  std::string start_map(const std::vector<StartMark>& marks, const std::string& title) const override;
  /// 3-D replays (sim/replay.h): the robot's bodies and the ball at the world's samples, each
  /// decision's command, each touch, the outcome as the picture's caption gives it.
  bool keep_replay(const std::string& title) override;
  std::string replay_page(const std::string& title, const std::string& before_html,
                          const std::string& after_html) override;
  /// The scripted controller of kick_oracle.h, candidate `index`.
  std::unique_ptr<Chooser> candidate(int index, const std::vector<CommandRange>& ranges) const override;
  std::string success_metric() const override { return play_on() ? "" : "goal"; }

  /// Starts an episode from a checked start (what reset() does after reading the record).
  void start_reset(const sim::EpisodeStart& start);
  const sim::Observation& observation() const { return obs_; }
  const KickMetrics& kick() const { return metrics_; }
  const sim::World& world() const { return world_; }
  bool play_on() const { return rules_ == KickRules::kPlayOn; }
  int touches() const { return touches_; }  ///< playing on: the touches so far in the episode

 private:
  static bool terminal_event(const sim::Events& e);
  void play_on_step(const sim::WalkCommand& c);
  // Playing on with a period: a phase's events, as they wait for the decision they reach.
  struct PendingEvents {
    double time;  // the contact's time, or the phase's end for its other events
    int contacts;
    sim::Events events;
  };
  void note_phase(const sim::StepResult& r);
  // Merges the pending events up to `until` into events_; returns the touches (recorded with the
  // ball where it was at the last decision, `ball`).
  int take_events(double until, const sim::Vec3d& ball);
  double ball_travel() const;  // from the start to now [m]
  std::string caption_of_last(bool short_caption) const;  // the outcome, as pictures and replays say it
  sim::EpisodeTrace trace_of_last(const std::string& title, bool short_caption) const;
  void install_trace();
  bool recording_ = false;
  sim::EpisodeTrace recorded_;
  sim::ReplayRecorder replay_;
  std::vector<sim::ReplayEpisode> replays_;  // kept for replay_page
  sim::World world_;
  double period_;
  KickRules rules_;
  int touches_ = 0;  // playing on: the touches so far
  double step_start_ = 0;  // the time at the start of the last step
  double time_limit_ = 0;  // playing on: the episode's end (the start's time_limit, or the world's)
  std::vector<OutputSpec> outputs_;
  sim::EpisodeStart start_;
  sim::Vec3d ball_start_;
  sim::Observation obs_;
  sim::Events events_;
  sim::WalkCommand command_;  // the last step's command, as the decision asked for it
  sim::Outcome outcome_;
  KickMetrics metrics_;
  bool over_ = false;
  double next_decision_ = 0;
  std::deque<sim::Observation> captured_;
  std::deque<PendingEvents> pending_;
};

}  // namespace fsrl::trainer
