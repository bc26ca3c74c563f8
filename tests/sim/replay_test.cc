// 3-D replays without a browser: the page's frames decode to the recorded samples exactly in
// float32 (an independent decoder of the documented encoding), the recorder keeps the samples it
// promises, text from outside cannot close the page's scripts or inject markup, and bad pages are
// refused. (replay_in_browser.py checks the same pages in Chromium.)
#include "fsrl/sim/replay.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "fsrl/error.h"

namespace fsrl::sim {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

// Walks straight into the ball (the left foot lined up) and lets it roll out, recording.
ReplayEpisode kick(World& world, ReplayRecorder& recorder, std::vector<Observation>* seen = nullptr) {
  world.set_trace([&](const Observation& o) {
    recorder.sample(world, o);
    if (seen) seen->push_back(o);
  });
  Observation o = world.reset({{2.5, 0.05, M_PI}, 1.5, 0.0, 0.0, 0.0});
  recorder.begin("kick", world, o);
  if (seen) seen->push_back(o);
  for (int phase = 1; phase <= 60; ++phase) {
    recorder.decision(o.time, phase, {0.12, 0, 0});
    const StepResult r = world.step({0.12, 0, 0});
    o = r.observation;
    if (r.events.touched) {
      const Outcome out = world.outcome();
      recorder.touch(r.events.touch_time, r.events.touch_foot, out.touch_position);
      break;
    }
  }
  world.set_trace({});
  return recorder.finish(world, "rolled");
}

std::string between(const std::string& text, const std::string& open, const std::string& close) {
  const std::size_t a = text.find(open);
  if (a == std::string::npos) return {};
  const std::size_t b = text.find(close, a + open.size());
  return text.substr(a + open.size(), b - a - open.size());
}

// The page's JSON (its data script).
nlohmann::json page_data(const std::string& html) {
  return nlohmann::json::parse(between(html, "<script id=\"fsrl-data\" type=\"application/json\">", "</script>"));
}

std::vector<unsigned char> from_base64(const std::string& s) {
  std::vector<unsigned char> out;
  unsigned bits = 0;
  int n = 0;
  for (const char c : s) {
    const char* digits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    const char* at = c ? std::strchr(digits, c) : nullptr;
    if (!at) continue;  // padding
    bits = bits << 6 | static_cast<unsigned>(at - digits);
    if ((n += 6) >= 8) {
      n -= 8;
      out.push_back(static_cast<unsigned char>(bits >> n & 0xff));
    }
  }
  return out;
}

// docs/simulator.md, "3-D replays": per channel, float32 bits XORed with the previous value,
// split into 4 byte planes; deflated; base64. Channels: time, ball xyz, then per body origin xyz
// and quaternion xyzw.
std::vector<float> decode(const std::string& data, std::size_t frames) {
  const std::vector<unsigned char> packed = from_base64(data);
  const std::size_t channels = 4 + 7 * 7;
  std::vector<unsigned char> planes(4 * channels * frames);
  uLongf size = static_cast<uLongf>(planes.size());
  EXPECT_EQ(uncompress(planes.data(), &size, packed.data(), static_cast<uLong>(packed.size())), Z_OK);
  EXPECT_EQ(size, planes.size());
  std::vector<float> values(channels * frames);
  for (std::size_t c = 0; c < channels; ++c) {
    std::uint32_t previous = 0;
    for (std::size_t i = 0; i < frames; ++i) {
      std::uint32_t x = 0;
      for (std::size_t b = 0; b < 4; ++b) x |= static_cast<std::uint32_t>(planes[(c * 4 + b) * frames + i]) << (8 * b);
      previous ^= x;
      std::memcpy(&values[c * frames + i], &previous, sizeof(float));
    }
  }
  return values;
}

TEST(ReplayTest, ThePagesFramesAreTheRecordedSamplesInFloat32) {
  World world;
  ReplayRecorder recorder;
  ReplayPage page;
  page.title = "a kick";
  page.episodes.push_back(kick(world, recorder));
  const ReplayEpisode& e = page.episodes.front();
  ASSERT_GT(e.frames.size(), 100u);
  ASSERT_EQ(e.touches.size(), 1u);
  const std::string html = replay_html(page);
  const auto data = page_data(html);
  const auto& ep = data["episodes"][0];
  ASSERT_EQ(ep["frames"].get<std::size_t>(), e.frames.size());
  const std::size_t n = e.frames.size();
  const std::vector<float> v = decode(ep["data"].get<std::string>(), n);
  for (std::size_t i = 0; i < n; ++i) {
    const ReplayFrame& f = e.frames[i];
    ASSERT_EQ(v[0 * n + i], static_cast<float>(f.time)) << i;
    ASSERT_EQ(v[1 * n + i], static_cast<float>(f.ball.x)) << i;
    ASSERT_EQ(v[2 * n + i], static_cast<float>(f.ball.y)) << i;
    ASSERT_EQ(v[3 * n + i], static_cast<float>(f.ball.z)) << i;
    const BodyFrame* bodies[] = {&f.bodies.torso,       &f.bodies.left_foot,  &f.bodies.right_foot,
                                 &f.bodies.left_thigh,  &f.bodies.left_tibia, &f.bodies.right_thigh,
                                 &f.bodies.right_tibia};
    for (std::size_t b = 0; b < 7; ++b) {
      const std::size_t c = 4 + 7 * b;
      ASSERT_EQ(v[c * n + i], static_cast<float>(bodies[b]->origin.x)) << i << " body " << b;
      ASSERT_EQ(v[(c + 1) * n + i], static_cast<float>(bodies[b]->origin.y)) << i << " body " << b;
      ASSERT_EQ(v[(c + 2) * n + i], static_cast<float>(bodies[b]->origin.z)) << i << " body " << b;
      // The quaternion is the body's rotation: it turns the x axis into the matrix's first column.
      const double qx = v[(c + 3) * n + i], qy = v[(c + 4) * n + i], qz = v[(c + 5) * n + i], qw = v[(c + 6) * n + i];
      EXPECT_NEAR(qx * qx + qy * qy + qz * qz + qw * qw, 1.0, 1e-6);
      const auto& r = bodies[b]->rotation;
      EXPECT_NEAR(1 - 2 * (qy * qy + qz * qz), r[0], 1e-6);
      EXPECT_NEAR(2 * (qx * qy + qz * qw), r[3], 1e-6);
      EXPECT_NEAR(2 * (qx * qz - qy * qw), r[6], 1e-6);
    }
  }
  EXPECT_EQ(ep["decisions"].size(), e.decisions.size());
  EXPECT_EQ(ep["touches"][0]["foot"], "left");
}

// The first sample 20 ms after the last one kept (the world reports every 5 ms, and at each
// phase's end), and every sample while a foot pushes the ball.
TEST(ReplayTest, KeepsASampleEvery20MsAndEveryPushAtTheWorldsRate) {
  World world;
  ReplayRecorder recorder;
  std::vector<Observation> seen;
  const ReplayEpisode e = kick(world, recorder, &seen);
  const double touch = e.touches.at(0).time;
  int near_touch = 0;
  for (std::size_t i = 1; i < e.frames.size(); ++i) {
    const double gap = e.frames[i].time - e.frames[i - 1].time;
    EXPECT_LE(gap, 0.02 + world.params().report_interval) << "after " << e.frames[i - 1].time;
    if (e.frames[i - 1].time >= touch && e.frames[i].time <= touch + 0.02) {  // the ball moving off the foot
      ++near_touch;
      EXPECT_NEAR(gap, world.params().report_interval, 1e-9) << "at " << e.frames[i].time;
    }
  }
  EXPECT_GE(near_touch, 3);  // the kick at the world's full rate
  EXPECT_LT(e.frames.size(), seen.size() / 2);  // and the walk thinned
  EXPECT_DOUBLE_EQ(e.frames.back().time, seen.back().time);  // the last sample is kept
  // Each kept frame is the sample of its time: the feet where the world said they were.
  for (const ReplayFrame& f : e.frames) {
    for (const Observation& o : seen) {
      if (o.time != f.time) continue;
      EXPECT_DOUBLE_EQ(f.bodies.left_foot.origin.x, o.left_foot.x) << f.time;
      EXPECT_DOUBLE_EQ(f.bodies.right_foot.origin.y, o.right_foot.y) << f.time;
      EXPECT_DOUBLE_EQ(f.ball.x, o.ball.x) << f.time;
    }
  }
}

// A title or outcome from a scenario or a file name is text from outside: it can neither close
// the page's scripts nor add markup, and a placeholder's name inside it stays text.
TEST(ReplayTest, TextFromOutsideCannotCloseAScriptOrAddMarkup) {
  World world;
  ReplayRecorder recorder;
  ReplayPage page;
  const std::string hostile = "</script><script>alert(1)</script><b>@VIEWER@ @DATA@";
  page.title = hostile;
  page.episodes.push_back(kick(world, recorder));
  page.episodes.back().title = hostile;
  page.episodes.back().outcome = hostile;
  const std::string html = replay_html(page);
  std::size_t closes = 0;
  for (std::size_t at = html.find("</script>"); at != std::string::npos; at = html.find("</script>", at + 1)) ++closes;
  EXPECT_EQ(closes, 3u);  // the data, the viewer, the starter: nothing else closes a script
  EXPECT_THAT(html, Not(HasSubstr("<b>")));
  EXPECT_THAT(html, Not(HasSubstr("<!--<")));
  EXPECT_THAT(html, HasSubstr("<title>&lt;/script&gt;&lt;script&gt;alert(1)&lt;/script&gt;&lt;b&gt;@VIEWER@ @DATA@</title>"));
  // The viewer is in the page once; the title's "@VIEWER@" is not replaced by it.
  const std::string viewer = between(html, "<script id=\"fsrl-viewer\" type=\"application/octet-stream\">", "</script>");
  ASSERT_GT(viewer.size(), 100000u);
  EXPECT_EQ(html.find(viewer.substr(0, 64)), html.rfind(viewer.substr(0, 64)));
  const auto data = page_data(html);
  EXPECT_EQ(data["title"], hostile);  // the same text, read back
  EXPECT_EQ(data["episodes"][0]["outcome"], hostile);
}

// Text that is not UTF-8 (a file name from elsewhere) is shown with replacement characters, not
// refused, and the page stays valid JSON.
TEST(ReplayTest, TextThatIsNotUtf8IsShownReplaced) {
  World world;
  ReplayRecorder recorder;
  ReplayPage page;
  page.title = "model \xff\xfe.h5";
  page.episodes.push_back(kick(world, recorder));
  const std::string html = replay_html(page);
  const auto data = page_data(html);
  EXPECT_EQ(data["title"], "model \xef\xbf\xbd\xef\xbf\xbd.h5");
}

TEST(ReplayTest, APageNeedsEpisodesWithFrames) {
  ReplayPage page;
  EXPECT_THAT([&] { replay_html(page); }, testing::ThrowsMessage<Error>(HasSubstr("a page needs at least one episode")));
  page.episodes.push_back({});
  page.episodes.back().title = "empty";
  EXPECT_THAT([&] { replay_html(page); }, testing::ThrowsMessage<Error>(HasSubstr("episode 'empty' has no frames")));
}

TEST(ReplayTest, RobotFramesAtATimeAreThoseOfThatSample) {
  World world;
  world.reset({{2.5, 0.0, M_PI}, 1.5, 0.0, 0.0, 0.0});
  std::vector<std::pair<Observation, RobotFrames>> seen;
  world.set_trace([&](const Observation& o) { seen.push_back({o, world.robot_frames(o.time)}); });
  for (int i = 0; i < 4; ++i) world.step({0.1, 0.02, 0.3});
  ASSERT_GT(seen.size(), 100u);
  for (const auto& [o, f] : seen) {
    EXPECT_DOUBLE_EQ(f.left_foot.origin.x, o.left_foot.x) << o.time;
    EXPECT_DOUBLE_EQ(f.left_foot.origin.y, o.left_foot.y) << o.time;
    EXPECT_DOUBLE_EQ(f.right_foot.origin.x, o.right_foot.x) << o.time;
    EXPECT_DOUBLE_EQ(f.torso.origin.x, o.robot.x) << o.time;
  }
  // At the end of the phase, the same as robot_frames() (the world's clock).
  const RobotFrames now = world.robot_frames(), at = world.robot_frames(seen.back().first.time);
  EXPECT_DOUBLE_EQ(now.left_tibia.origin.z, at.left_tibia.origin.z);
  EXPECT_DOUBLE_EQ(now.right_thigh.origin.y, at.right_thigh.origin.y);
}

}  // namespace
}  // namespace fsrl::sim
