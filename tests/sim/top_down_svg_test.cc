// The top-down picture holds the goal, a footprint per foot and phase, the start pose, the
// ball's path to where it came to rest, the touch, a caption and a scale bar; text is escaped.
#include "fsrl/sim/top_down_svg.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace fsrl::sim {
namespace {

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

TEST(TopDownSvgTest, DrawsTheEpisode) {
  World world;
  EpisodeTrace trace;
  world.set_trace([&](const Observation& o) { trace.samples.push_back(o); });
  trace.samples.push_back(world.reset({{2.5, 0.0, M_PI}, 1.5, 0.0, 0.0, 0.0}));
  for (int i = 0; i < 6; ++i) world.step({0.12, 0, 0});
  trace.title = "six phases";
  const std::string svg = top_down_svg(trace);
  EXPECT_THAT(svg, testing::StartsWith("<svg xmlns='http://www.w3.org/2000/svg'"));
  EXPECT_THAT(svg, testing::HasSubstr("six phases"));
  EXPECT_EQ(count(svg, "<rect x="), 2 * 5 + 1);  // both feet at 5 phase starts, and the goal
  EXPECT_EQ(count(svg, "<polyline"), 2);         // robot path and ball path
  EXPECT_GE(count(svg, "<circle"), 4);           // posts, penalty mark, ball
  EXPECT_EQ(count(svg, "<polygon"), 1);          // the start pose
  EXPECT_THAT(svg, testing::HasSubstr(">0.5 m</text>"));
  EXPECT_GT(trace.samples.size(), 6u * 50);      // a sample every 5 ms
}

// Touches are crosses; a highlighted stretch is a band over the samples within its times, named
// in the legend; none, no band and no name.
TEST(TopDownSvgTest, TouchesAndHighlightedStretches) {
  World world;
  EpisodeTrace trace;
  world.set_trace([&](const Observation& o) { trace.samples.push_back(o); });
  trace.samples.push_back(world.reset({{2.5, 0.0, M_PI}, 1.5, 0.0, 0.0, 0.0}));
  for (int i = 0; i < 6; ++i) world.step({0.12, 0, 0});
  const std::string plain = top_down_svg(trace);
  EXPECT_EQ(count(plain, "stroke-opacity='0.55'"), 0u);
  EXPECT_EQ(count(plain, "red band"), 0u);
  trace.touches = {{1.5, 0.0, 0.05}, {1.2, 0.1, 0.05}};
  trace.highlighted = {{0.0, 0.5}, {1.0, 1.2}, {5.0, 6.0}};  // the last one after the episode
  trace.highlight_name = "fault <state>";
  const std::string svg = top_down_svg(trace);
  EXPECT_EQ(count(svg, "<path d='M"), 2u);                 // a cross per touch
  EXPECT_EQ(count(svg, "stroke-opacity='0.55'"), 2u);      // the stretches with samples
  EXPECT_THAT(svg, testing::HasSubstr("red band: fault &lt;state&gt;"));
}

TEST(TopDownSvgTest, TheBallRollsToWhereItStopped) {
  World world;
  EpisodeTrace trace;
  world.set_trace([&](const Observation& o) { trace.samples.push_back(o); });
  trace.samples.push_back(world.reset({{2.5, 0.05, M_PI}, 1.5, 0.0, 0.0, 0.0}));
  bool touched = false;
  for (int i = 0; i < 60 && !touched; ++i) touched = world.step({0.12, 0, 0}).events.touched;
  ASSERT_TRUE(touched);
  trace.outcome = world.outcome();
  trace.title = "kick <b>&</b> 'roll'";
  trace.caption = "Goal";
  const std::string svg = top_down_svg(trace);
  // The trace holds the whole roll, the analytic glide's too: its last sample is the rest.
  const Vec3d rest = trace.outcome->rest_position;
  EXPECT_LT(std::hypot(rest.x - trace.samples.back().ball.x, rest.y - trace.samples.back().ball.y), 1e-3);
  const std::size_t ball_path = svg.find("stroke-dasharray='6,4'");
  ASSERT_NE(ball_path, std::string::npos);
  const std::string path = svg.substr(ball_path, svg.find("/>", ball_path) - ball_path);
  const std::string points = path.substr(path.find("points='") + 8, path.rfind('\'') - path.find("points='") - 8);
  // No point twice in a row (a resting ball adds none), and far fewer points than samples.
  std::vector<std::string> drawn;
  for (std::size_t at = 0; at < points.size();) {
    const std::size_t end = std::min(points.find(' ', at), points.size());
    drawn.push_back(points.substr(at, end - at));
    at = end + 1;
  }
  for (std::size_t i = 1; i < drawn.size(); ++i) EXPECT_NE(drawn[i], drawn[i - 1]);
  EXPECT_LT(drawn.size(), trace.samples.size());
  // The path ends where the rest is drawn (the white ball with a black edge), left of (towards
  // the goal from) the start.
  const std::size_t rest_circle = svg.find("fill='white' stroke='black'");
  ASSERT_NE(rest_circle, std::string::npos);
  const std::size_t circle = svg.rfind("<circle cx='", rest_circle);
  const std::string cx = svg.substr(circle + 12, svg.find('\'', circle + 12) - circle - 12);
  const std::size_t cy_at = svg.find("cy='", circle) + 4;
  const std::string cy = svg.substr(cy_at, svg.find('\'', cy_at) - cy_at);
  EXPECT_EQ(drawn.back(), cx + "," + cy);
  EXPECT_LT(std::stod(cx), std::stod(drawn.front().substr(0, drawn.front().find(','))) - 0.5 * 400);
  EXPECT_EQ(count(svg, "stroke='#e53935'"), 1);  // the touch
  EXPECT_THAT(svg, testing::HasSubstr("kick &lt;b&gt;&amp;&lt;/b&gt; &apos;roll&apos;"));
  EXPECT_THAT(svg, testing::Not(testing::HasSubstr("<b>")));
  EXPECT_THAT(svg, testing::HasSubstr(">Goal. Arrow: start pose"));
}

TEST(TopDownSvgTest, AFixedFrameDrawsEveryEpisodeAtTheSameSize) {
  World world;
  EpisodeTrace a, b;
  for (EpisodeTrace* t : {&a, &b}) {
    t->frame = std::array<double, 4>{-0.5, -1.2, 2.7, 1.2};
    t->scale = 100;
    t->legend = false;
  }
  a.samples.push_back(world.reset({{2.5, 0.0, M_PI}, 1.5, 0.0, 0.0, 0.0}));
  b.samples.push_back(world.reset({{1.6, 0.9, -M_PI / 2}, 1.5, 0.0, 0.0, 0.0}));
  const std::string sa = top_down_svg(a), sb = top_down_svg(b);
  EXPECT_THAT(sa, testing::StartsWith("<svg xmlns='http://www.w3.org/2000/svg' width='320.0' height='276.0'>"));
  EXPECT_EQ(sa.substr(0, sa.find('\n')), sb.substr(0, sb.find('\n')));
  EXPECT_THAT(sa, testing::Not(testing::HasSubstr("Arrow: start pose")));  // no legend
}

TEST(TopDownSvgTest, TheStartMapColoursEveryStartByItsOutcome) {
  StartMap m;
  m.points = {{2.5, 0, 2}, {2.0, 0.8, 1}, {2.0, -0.8, 0}, {1.6, 0.9, 2}};
  m.ball = {1.5, 0, 0.05};
  m.frame = {-0.5, -1.2, 2.7, 1.2};
  m.title = "starts & <outcomes>";
  m.names = {"no touch", "touch", "goal"};
  const std::string svg = start_map_svg(m);
  EXPECT_EQ(count(svg, "r='5' fill='#ffffff'"), 2u);
  EXPECT_EQ(count(svg, "r='5' fill='#ff9800'"), 1u);
  EXPECT_EQ(count(svg, "r='5' fill='#e53935'"), 1u);
  EXPECT_THAT(svg, testing::HasSubstr("white: goal (2), orange: touch (1), red: no touch (1)"));
  EXPECT_THAT(svg, testing::HasSubstr("starts &amp; &lt;outcomes&gt;"));
}

}  // namespace
}  // namespace fsrl::sim
