// 3-D replays: recording a World's samples, encoding them (float32, exact) and writing the page
// around the three.js viewer that the build bundled (replay_assets.h).
#include "fsrl/sim/replay.h"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>

#include "fsrl/error.h"
#include "fsrl/text.h"
#include "fsrl/sim/leg_kinematics.h"
#include "replay_assets.h"
#include "world_impl.h"

namespace fsrl::sim {
namespace {

constexpr int kBodies = 7;
constexpr double kMoving = 0.01;  // [m/s]: the ball moves (ReplayRecorder: a push at the full rate)  // RobotFrames' order: torso, left foot, right foot, thighs, tibias
constexpr int kChannels = 4 + 7 * kBodies;  // time, ball xyz; per body origin xyz, quaternion xyzw

const BodyFrame& body(const RobotFrames& f, int i) {
  const BodyFrame* all[kBodies] = {&f.torso,      &f.left_foot,  &f.right_foot, &f.left_thigh,
                                   &f.left_tibia, &f.right_thigh, &f.right_tibia};
  return *all[i];
}

// The unit quaternion (x, y, z, w) of a rotation matrix (row-major), Shepperd's method.
std::array<double, 4> quaternion(const std::array<double, 9>& r) {
  const double m00 = r[0], m01 = r[1], m02 = r[2], m10 = r[3], m11 = r[4], m12 = r[5], m20 = r[6], m21 = r[7],
               m22 = r[8];
  const double trace = m00 + m11 + m22;
  std::array<double, 4> q;
  if (trace > 0) {
    const double s = 2 * std::sqrt(trace + 1);
    q = {(m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, s / 4};
  } else if (m00 > m11 && m00 > m22) {
    const double s = 2 * std::sqrt(1 + m00 - m11 - m22);
    q = {s / 4, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s};
  } else if (m11 > m22) {
    const double s = 2 * std::sqrt(1 + m11 - m00 - m22);
    q = {(m01 + m10) / s, s / 4, (m12 + m21) / s, (m02 - m20) / s};
  } else {
    const double s = 2 * std::sqrt(1 + m22 - m00 - m11);
    q = {(m02 + m20) / s, (m12 + m21) / s, s / 4, (m10 - m01) / s};
  }
  return q;
}

// The frames as the page reads them: float32 per channel and frame, each XORed with the
// channel's previous value (a body at rest gives zeros), split into byte planes (the high bytes
// of smooth signals repeat), deflated (zlib), base64. Exact: the page undoes each step.
std::string encode_frames(const std::vector<ReplayFrame>& frames) {
  const std::size_t n = frames.size();
  std::vector<std::uint32_t> bits(kChannels * n);
  auto put = [&](std::size_t channel, std::size_t i, double v) {
    const float f = static_cast<float>(v);
    std::memcpy(&bits[channel * n + i], &f, sizeof f);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const ReplayFrame& f = frames[i];
    put(0, i, f.time);
    put(1, i, f.ball.x);
    put(2, i, f.ball.y);
    put(3, i, f.ball.z);
    for (int b = 0; b < kBodies; ++b) {
      const BodyFrame& bf = body(f.bodies, b);
      const auto q = quaternion(bf.rotation);
      const double v[7] = {bf.origin.x, bf.origin.y, bf.origin.z, q[0], q[1], q[2], q[3]};
      for (int k = 0; k < 7; ++k) put(static_cast<std::size_t>(4 + 7 * b + k), i, v[k]);
    }
  }
  std::vector<std::uint8_t> planes(4 * bits.size());
  for (std::size_t c = 0; c < static_cast<std::size_t>(kChannels); ++c) {
    std::uint32_t previous = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint32_t x = bits[c * n + i] ^ previous;
      previous = bits[c * n + i];
      for (std::size_t byte = 0; byte < 4; ++byte) {
        planes[(c * 4 + byte) * n + i] = static_cast<std::uint8_t>(x >> (8 * byte));
      }
    }
  }
  uLongf size = compressBound(static_cast<uLong>(planes.size()));
  std::vector<std::uint8_t> packed(size);
  if (compress2(packed.data(), &size, planes.data(), static_cast<uLong>(planes.size()), 9) != Z_OK) {
    throw Error("replay: cannot compress the frames");
  }
  packed.resize(size);
  return base64({reinterpret_cast<const char*>(packed.data()), packed.size()});
}

nlohmann::json vec(const Vec3d& v) { return {v.x, v.y, v.z}; }

// JSON inside a <script> element: every '<' as \u003c (JSON allows '<' in strings only), so that
// no "</script" closes the element and no "<!--" changes how the parser reads it.
std::string script_safe(const std::string& json) {
  std::string out;
  out.reserve(json.size());
  for (const char c : json) {
    if (c == '<') {
      out += "\\u003c";
    } else {
      out += c;
    }
  }
  return out;
}

// The template with each @NAME@ replaced, in one pass (a value may contain any text).
std::string filled(const std::string& text, const std::vector<std::pair<std::string, std::string>>& values) {
  std::string out;
  std::size_t at = 0;
  for (std::size_t open = text.find('@'); open != std::string::npos; open = text.find('@', at)) {
    const std::size_t close = text.find('@', open + 1);
    if (close == std::string::npos) break;
    const std::string name = text.substr(open + 1, close - open - 1);
    const auto value = std::find_if(values.begin(), values.end(), [&](const auto& v) { return v.first == name; });
    if (value == values.end()) {  // not a placeholder: keep the '@' and look on from the next one
      out.append(text, at, open + 1 - at);
      at = open + 1;
      continue;
    }
    out.append(text, at, open - at);
    out += value->second;
    at = close + 1;
  }
  out.append(text, at, std::string::npos);
  return out;
}

}  // namespace

void ReplayRecorder::begin(const std::string& title, const World& world, const Observation& start) {
  episode_ = {};
  episode_.title = title;
  episode_.target_x = start.target_x;
  episode_.target_y = start.target_y;
  keep(world, start);
}

void ReplayRecorder::keep(const World& world, const Observation& o) {
  episode_.frames.push_back({o.time, world.robot_frames(o.time), o.ball});
  last_ = o;
  last_kept_ = true;
}

void ReplayRecorder::sample(const World& world, const Observation& o) {
  if (episode_.frames.empty()) return;  // not begun
  // A foot pushing the ball: near it while the ball moves.
  const auto near = [&](const Pose2& foot) { return std::hypot(foot.x - o.ball.x, foot.y - o.ball.y) < near_; };
  const bool pushed = std::hypot(o.ball_velocity.x, o.ball_velocity.y) > kMoving && (near(o.left_foot) || near(o.right_foot));
  if (o.time - episode_.frames.back().time >= spacing_ - 1e-9 || pushed) {
    keep(world, o);
  } else {
    last_ = o;
    last_kept_ = false;
  }
}

void ReplayRecorder::decision(double time, int phase, const WalkCommand& command) {
  episode_.decisions.push_back({time, phase, command});
}

void ReplayRecorder::touch(double time, Foot foot, const Vec3d& ball) { episode_.touches.push_back({time, foot, ball}); }

ReplayEpisode ReplayRecorder::finish(const World& world, const std::string& outcome) {
  if (!last_kept_ && !episode_.frames.empty()) keep(world, last_);
  episode_.outcome = outcome;
  ReplayEpisode e = std::move(episode_);
  episode_ = {};
  return e;
}

std::string replay_html(const ReplayPage& page) {
  if (page.episodes.empty()) throw Error("replay: a page needs at least one episode");
  const LegGeometry legs;
  nlohmann::json data = {
      {"title", page.title},
      {"field", {{"length", page.field.length}, {"width", page.field.width},
                 {"carpet_length", page.field.carpet_length}, {"carpet_width", page.field.carpet_width},
                 {"goal_width", page.goal_width}}},
      {"ball_radius", page.ball_radius},
      // Box sizes [m] of the bodies as the world has them, centred on their frames (the segments,
      // rods in the world: from the upper joint down).
      {"bodies", {{"torso", {2 * kTorsoHalf[0], 2 * kTorsoHalf[1], 2 * kTorsoHalf[2]}},
                  {"foot", {2 * kFootHalf[0], 2 * kFootHalf[1], 2 * kFootHalf[2]}},
                  {"thigh", {2 * kSegmentRadius, 2 * kSegmentRadius, legs.thigh}},
                  {"tibia", {2 * kSegmentRadius, 2 * kSegmentRadius, legs.tibia}}}},
      {"episodes", nlohmann::json::array()}};
  for (const ReplayEpisode& e : page.episodes) {
    if (e.frames.empty()) throw Error("replay: episode '" + e.title + "' has no frames");
    nlohmann::json ep = {{"title", e.title},
                         {"outcome", e.outcome},
                         {"target", {e.target_x, e.target_y}},
                         {"frames", e.frames.size()},
                         {"data", encode_frames(e.frames)},
                         {"decisions", nlohmann::json::array()},
                         {"touches", nlohmann::json::array()}};
    for (const ReplayDecision& d : e.decisions) {
      ep["decisions"].push_back({d.time, d.phase, d.command.vx, d.command.vy, d.command.vtheta});
    }
    for (const ReplayTouch& t : e.touches) {
      ep["touches"].push_back({{"time", t.time}, {"foot", t.foot == Foot::kLeft ? "left" : "right"}, {"ball", vec(t.ball)}});
    }
    data["episodes"].push_back(std::move(ep));
  }
  const bool report = !page.before_html.empty() || !page.after_html.empty();
  return filled(replay_template(), {{"TITLE", xml_text(page.title)},
                                    {"LAYOUT", report ? "report" : "replay"},
                                    {"BEFORE", page.before_html},
                                    {"AFTER", page.after_html},
                                    {"DATA", script_safe(data.dump(-1, ' ', true, nlohmann::json::error_handler_t::replace))},
                                    {"VIEWER", base64({reinterpret_cast<const char*>(assets::replay_viewer_gz), assets::replay_viewer_gz_size})}});
}

}  // namespace fsrl::sim
