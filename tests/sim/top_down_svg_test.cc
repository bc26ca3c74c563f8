// The top-down picture holds the goal, a footprint per foot and phase, and the ball's path.
#include "fsrl/sim/top_down_svg.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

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
  EXPECT_GT(trace.samples.size(), 6u * 50);      // a sample every 5 ms
}

}  // namespace
}  // namespace fsrl::sim
