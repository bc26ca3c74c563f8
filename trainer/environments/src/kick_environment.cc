// The in-walk kick environment: the Simbody world of sim/ behind the scenario's tables.
#include <cmath>
#include <cstdio>
#include <array>
#include <deque>

#include "fsrl/error.h"
#include "fsrl/sim/world.h"
#include "fsrl/learning/environment.h"
#include "fsrl/environments/kick_environment.h"
#include "fsrl/environments/kick_metrics.h"

namespace fsrl::trainer {
namespace {

void pose(RecordWriter& parent, const char* key, const sim::Pose2& p) {
  RecordWriter& t = parent.child(key);
  t.number("x", p.x);
  t.number("y", p.y);
  t.number("theta", p.theta);
  t.done();
}

void vec(RecordWriter& parent, const char* key, const sim::Vec3d& v) {
  RecordWriter& t = parent.child(key);
  t.number("x", v.x);
  t.number("y", v.y);
  t.number("z", v.z);
  t.done();
}

// The world settings a scenario may give the kick world: the gait's half-step (the walk
// engine's phase, 0.2625 s by default), in [0.15, 0.5] s, and its `max_change`, the largest
// change of each command component from one phase to the next as a fraction of its range
// (one third by default), in [0.05, 1].
sim::WorldParams with_settings(sim::WorldParams p, const char* environment, const EnvironmentOptions& options) {
  WorldSettings world(environment, options);
  p.walk.half_step = world.take("half_step", p.walk.half_step, 0.15, 0.5);
  p.walk.max_change_fraction = world.take("max_change", p.walk.max_change_fraction, 0.05, 1.0);
  world.finish();
  return p;
}

const bool registered = register_environment("inwalk_kick", [](const EnvironmentOptions& options) {
  return std::make_unique<KickEnvironment>(options.decision_period, with_settings({}, "inwalk_kick", options));
});
const bool registered_field = register_environment("soccer_field", [](const EnvironmentOptions& options) {
  return std::make_unique<KickEnvironment>(options.decision_period,
                                           with_settings(soccer_field_params(), "soccer_field", options),
                                           KickRules::kPlayOn);
});

}  // namespace

sim::WorldParams soccer_field_params() {
  sim::WorldParams p;
  p.ball_integrator = sim::WorldParams::BallIntegrator::kOwnEquations;
  return p;
}

KickEnvironment::KickEnvironment(double decision_period, const sim::WorldParams& params, KickRules rules)
    : world_(params), period_(decision_period), rules_(rules) {
  outputs_ = {{"vx", {{"mm/s", 1e-3}, {"m/s", 1.0}}},
              {"vy", {{"mm/s", 1e-3}, {"m/s", 1.0}}},
              {"vtheta", {{"deg/s", M_PI / 180}, {"rad/s", 1.0}}}};
  install_trace();
}

void KickEnvironment::set_recording(bool on) {
  if (on == recording_) return;
  recording_ = on;
  install_trace();
}

namespace {

constexpr std::array<double, 4> kThumbnailFrame = {-0.5, -1.2, 2.7, 1.2};

}  // namespace

std::string KickEnvironment::caption_of_last(bool short_caption) const {
  char caption[160];  // a thumbnail's is short enough for its width
  if (play_on()) {
    std::snprintf(caption, sizeof caption, "%d touch%s, the ball moved %.2f m", touches_, touches_ == 1 ? "" : "es",
                  ball_travel());
  } else if (metrics_.touched) {
    std::snprintf(caption, sizeof caption, short_caption ? "%s, rolled %.2f m; DE %.3f, AE %.3f"
                                                         : "%s: rolled %.2f m; DistanceError %.3f, AngleError %.3f",
                  metrics_.goal ? "Goal" : "No goal", outcome_.distance, metrics_.distance_error,
                  metrics_.angle_error);
  } else {
    return "No touch";
  }
  return caption;
}

sim::EpisodeTrace KickEnvironment::trace_of_last(const std::string& title, bool short_caption) const {
  sim::EpisodeTrace t = recorded_;
  t.title = title;
  t.goal_width = kGoalWidth;
  if (!play_on() && metrics_.touched) t.outcome = outcome_;
  t.caption = caption_of_last(short_caption);
  return t;
}

std::string KickEnvironment::picture(const std::string& title) const {
  if (recorded_.samples.empty()) return {};
  return sim::top_down_svg(trace_of_last(title, false));
}

std::string KickEnvironment::thumbnail(const std::string& title) const {
  if (recorded_.samples.empty()) return {};
  sim::EpisodeTrace t = trace_of_last(title, true);
  t.frame = kThumbnailFrame;
  t.scale = 100;
  t.legend = false;
  return sim::top_down_svg(t);
}

EpisodeDrawing::StartMark KickEnvironment::start_mark() const {
  if (play_on()) return {start_.robot.x, start_.robot.y, touches_ > 0 ? 2 : 0};
  return {start_.robot.x, start_.robot.y, metrics_.goal ? 2 : metrics_.touched ? 1 : 0};
}

double KickEnvironment::ball_travel() const {
  return std::hypot(obs_.ball.x - ball_start_.x, obs_.ball.y - ball_start_.y);
}

std::string KickEnvironment::start_map(const std::vector<StartMark>& marks, const std::string& title) const {
  sim::StartMap m;
  for (const StartMark& k : marks) m.points.push_back({k.x, k.y, k.outcome});
  m.ball = ball_start_;
  m.frame = kThumbnailFrame;
  m.scale = 150;
  m.field = world_.params().field;
  m.goal_width = kGoalWidth;
  m.title = title;
  m.names = play_on() ? std::array<std::string, 3>{"no touch", "", "touched"}
                      : std::array<std::string, 3>{"no touch", "touched, no goal", "goal"};
  return sim::start_map_svg(m);
}

bool KickEnvironment::keep_replay(const std::string& title) {
  if (!replay_.recording()) return false;
  replays_.push_back(replay_.finish(world_, caption_of_last(false)));
  replays_.back().title = title;
  return true;
}

std::string KickEnvironment::replay_page(const std::string& title, const std::string& before_html,
                                         const std::string& after_html) {
  if (replays_.empty()) return {};
  sim::ReplayPage page;
  page.title = title;
  page.field = world_.params().field;
  page.goal_width = kGoalWidth;
  page.ball_radius = world_.params().ball.radius;
  page.episodes = std::move(replays_);
  page.before_html = before_html;
  page.after_html = after_html;
  replays_.clear();
  return sim::replay_html(page);
}

void KickEnvironment::install_trace() {
  if (period_ <= 0 && !recording_) {
    world_.set_trace({});
    return;
  }
  world_.set_trace([this](const sim::Observation& o) {
    if (recording_) {
      recorded_.samples.push_back(o);
      replay_.sample(world_, o);
    }
    if (period_ > 0 && o.time >= next_decision_ - 1e-9) {
      captured_.push_back(o);
      next_decision_ += period_;
    }
  });
}

void KickEnvironment::describe(RecordWriter& world) const {
  const auto& p = world_.params();
  world.number("field_length", p.field.length);
  world.number("field_width", p.field.width);
  world.number("goal_width", kGoalWidth);
  world.number("ball_radius", p.ball.radius);
  world.number("half_step", p.walk.half_step);
  world.number("max_change", p.walk.max_change_fraction);
  world.number("timeout", p.timeout);
}

void KickEnvironment::reset(RecordReader& start) {
  sim::EpisodeStart s;
  {
    RecordReader& robot = start.table("robot");
    s.robot = {robot.number("x"), robot.number("y"), robot.number("theta")};
    robot.finish();
  }
  {
    RecordReader& ball = start.table("ball");
    s.ball_x = ball.number("x");
    s.ball_y = ball.number("y");
    ball.finish();
  }
  {
    RecordReader& target = start.table("target");
    s.target_x = target.number("x");
    s.target_y = target.number("y");
    target.finish();
  }
  // Playing on, a start may end its episode earlier than the world's time limit.
  double limit = world_.params().timeout;
  if (play_on() && start.present("time_limit")) {
    limit = start.number("time_limit");
    if (!(limit > 0 && limit <= world_.params().timeout)) {
      char message[128];
      std::snprintf(message, sizeof message, "start: time_limit %g must be in (0, %g] s", limit,
                    world_.params().timeout);
      throw Error(message);
    }
  }
  start_reset(s);
  time_limit_ = limit;
}

void KickEnvironment::start_reset(const sim::EpisodeStart& s) {
  // The world refuses a bad start before it changes anything; so does this environment. The
  // trace runs only while stepping, never inside reset.
  const sim::Observation first = world_.reset(s);  // throws fsrl::Error for a start it refuses
  captured_.clear();
  pending_.clear();
  next_decision_ = period_;
  if (recording_) {
    recorded_.samples.clear();
    recorded_.touches.clear();
    recorded_.highlighted.clear();
    recorded_.highlight_name.clear();
    recorded_.field = world_.params().field;
  }
  obs_ = first;
  if (recording_) {
    recorded_.samples.push_back(obs_);
    replay_.begin("", world_, obs_);
  }
  start_ = s;
  ball_start_ = obs_.ball;
  events_ = {};
  metrics_ = no_touch_metrics(ball_start_, s.target_x, s.target_y);
  outcome_ = {};
  touches_ = 0;
  command_ = {};
  time_limit_ = world_.params().timeout;
  over_ = false;
}

void KickEnvironment::highlight(const std::string& label) {
  if (!recording_ || label.empty()) return;
  auto& stretches = recorded_.highlighted;
  if (!stretches.empty() && stretches.back().second >= step_start_ - 1e-9) {
    stretches.back().second = obs_.time;  // the stretch goes on
  } else {
    stretches.emplace_back(step_start_, obs_.time);
  }
  if (recorded_.highlight_name.empty()) recorded_.highlight_name = label;
}

void KickEnvironment::step(std::span<const double> command) {
  const sim::WalkCommand c{command[0], command[1], command[2]};
  command_ = c;
  step_start_ = obs_.time;
  if (recording_) {
    replay_.decision(obs_.time, static_cast<int>(obs_.time / world_.params().walk.half_step + 1e-9) + 1, c);
  }
  if (play_on()) {
    play_on_step(c);
    return;
  }
  if (period_ > 0 && !captured_.empty()) {  // a decision inside the phase already simulated
    obs_ = captured_.front();
    captured_.pop_front();
    events_ = {};
    return;
  }
  sim::StepResult r = world_.step(c);
  while (period_ > 0 && captured_.empty() && !terminal_event(r.events)) r = world_.step(c);
  events_ = r.events;
  obs_ = r.observation;
  if (period_ > 0 && !terminal_event(r.events)) {
    obs_ = captured_.front();
    captured_.pop_front();
    events_ = {};
  } else {
    captured_.clear();  // the phase ended the episode: later decisions never happen
  }
  if (events_.touched) {
    outcome_ = world_.outcome();
    if (recording_) replay_.touch(events_.touch_time, events_.touch_foot, outcome_.touch_position);
    metrics_ = kick_metrics(ball_start_, outcome_, start_.target_x, start_.target_y);
    over_ = true;
  }
  if (events_.timeout) over_ = true;
}

void KickEnvironment::play_on_step(const sim::WalkCommand& c) {
  const sim::Vec3d ball = obs_.ball;
  // The phases up to the next decision: the one phase of a half-step decision, or those until
  // one holds the next decision's time (or the world's time is up); the decision then gets what
  // happened since the last one.
  bool world_end = false;  // the world's time is up before the next decision's
  if (period_ <= 0) {
    const sim::StepResult r = world_.step(c);
    note_phase(r);
    captured_.push_back(r.observation);
    world_end = r.events.timeout;
  }
  while (captured_.empty() && !world_end) {
    const sim::StepResult r = world_.step(c);
    note_phase(r);
    world_end = r.events.timeout && captured_.empty();
    if (world_end) captured_.push_back(r.observation);
  }
  obs_ = captured_.front();
  captured_.pop_front();
  const int touches = take_events(obs_.time, ball);
  touches_ += touches;
  if (recording_) recorded_.touches.insert(recorded_.touches.end(), touches, ball);
  events_.timeout = world_end || obs_.time >= time_limit_ - 1e-9;
  over_ = events_.timeout;
}

void KickEnvironment::note_phase(const sim::StepResult& r) {
  if (r.events.contact) {
    sim::Events touch;
    touch.contact = true;
    touch.contact_foot = r.events.contact_foot;
    touch.contact_time = r.events.contact_time;
    pending_.push_back({r.events.contact_time, 1, touch});
  }
  sim::Events rest = r.events;
  rest.contact = false;
  rest.touched = false;
  pending_.push_back({r.observation.time, 0, rest});
}

int KickEnvironment::take_events(double until, const sim::Vec3d& ball) {
  events_ = {};
  int touches = 0;
  while (!pending_.empty() && pending_.front().time <= until + 1e-9) {
    const sim::Events& e = pending_.front().events;
    if (e.contact && !events_.contact) {  // the first touch since the last decision names the foot
      events_.contact = true;
      events_.contact_foot = e.contact_foot;
      events_.contact_time = e.contact_time;
    }
    touches += pending_.front().contacts;
    if (recording_ && pending_.front().contacts > 0) replay_.touch(e.contact_time, e.contact_foot, ball);
    if (pending_.front().contacts == 0) {  // a phase's end: its state-like events are the latest
      events_.ball_at_rest = e.ball_at_rest;
      events_.stepped_on_ball = events_.stepped_on_ball || e.stepped_on_ball;
      events_.robot_off_field = events_.robot_off_field || e.robot_off_field;
      events_.ball_off_field = events_.ball_off_field || e.ball_off_field;
    }
    pending_.pop_front();
  }
  return touches;
}

bool KickEnvironment::terminal_event(const sim::Events& e) {
  return e.touched || e.timeout || e.robot_off_field || e.ball_off_field || e.stepped_on_ball;
}

void KickEnvironment::observe(RecordWriter& obs) const {
  pose(obs, "robot", obs_.robot);
  pose(obs, "left_foot", obs_.left_foot);
  pose(obs, "right_foot", obs_.right_foot);
  vec(obs, "ball", obs_.ball);
  vec(obs, "ball_velocity", obs_.ball_velocity);
  RecordWriter& t = obs.child("target");
  t.number("x", obs_.target_x);
  t.number("y", obs_.target_y);
  t.done();
  obs.number("phase_type", obs_.phase_type);
  obs.number("phase_time", obs_.phase_time);
  obs.number("time", obs_.time);
  RecordWriter& c = obs.child("command");
  c.number("vx", command_.vx);
  c.number("vy", command_.vy);
  c.number("vtheta", command_.vtheta);
  c.done();
  if (play_on()) obs.number("touches", touches_);
}

void KickEnvironment::events(RecordWriter& event) const {
  if (play_on()) {
    event.boolean("touched", events_.contact);
    if (events_.contact) {
      event.string("foot", events_.contact_foot == sim::Foot::kLeft ? "left" : "right");
    } else {
      event.clear("foot");
    }
    event.boolean("ball_at_rest", events_.ball_at_rest);
    event.boolean("stepped_on_ball", events_.stepped_on_ball);
    event.boolean("robot_off_field", events_.robot_off_field);
    event.boolean("ball_off_field", events_.ball_off_field);
    event.boolean("timeout", events_.timeout);
    return;
  }
  event.boolean("touched", events_.touched);
  if (events_.touched) {
    event.string("foot", events_.touch_foot == sim::Foot::kLeft ? "left" : "right");
    event.number("psi_error", metrics_.psi_error);
    event.number("alpha_error", metrics_.alpha_error);
    RecordWriter& rest = event.child("rest");
    rest.number("x", outcome_.rest_position.x);
    rest.number("y", outcome_.rest_position.y);
    rest.done();
    event.number("direction", outcome_.direction);
    event.number("distance", outcome_.distance);
  } else {
    for (const char* k : {"foot", "psi_error", "alpha_error", "rest", "direction", "distance"}) {
      event.clear(k);
    }
  }
  event.boolean("stepped_on_ball", events_.stepped_on_ball);
  event.boolean("robot_off_field", events_.robot_off_field);
  event.boolean("ball_off_field", events_.ball_off_field);
  event.boolean("timeout", events_.timeout);
}

std::vector<std::string> KickEnvironment::metric_names() const {
  if (play_on()) return {"touches", "ball_travel", "sim_time"};
  return {"distance_error", "angle_error", "touched", "goal", "sim_time"};
}

void KickEnvironment::metrics(std::span<double> out) const {
  if (play_on()) {
    out[0] = touches_;
    out[1] = ball_travel();
    out[2] = obs_.time;
    return;
  }
  out[0] = metrics_.distance_error;
  out[1] = metrics_.angle_error;
  out[2] = metrics_.touched ? 1 : 0;
  out[3] = metrics_.goal ? 1 : 0;
  out[4] = obs_.time;
}

}  // namespace fsrl::trainer
