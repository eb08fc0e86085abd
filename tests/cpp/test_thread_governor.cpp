// ThreadGovernor on a simulated machine: each team size has a step rate (steps per second of wall
// time) that the test sets, and may change in the middle (another program starts or stops). The
// governor sees only the step durations, as in Scene::run.
#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <utility>

#include "yade_ext/core/thread_governor.hpp"

using yade_ext::ThreadGovernor;

namespace {

struct Machine {
  explicit Machine(std::function<double(int, double)> r) : rate(std::move(r)) {}
  // rate(threads, wall time) in steps/s
  std::function<double(int, double)> rate;
  double wall = 0;
  long step = 0;
  std::map<int, double> seconds_on;  // wall time spent with each team size

  // Runs the governor for `seconds` of simulated wall time; returns the steps done.
  long run(ThreadGovernor& g, double seconds) {
    const double end = wall + seconds;
    long steps = 0;
    while (wall < end) {
      const int team = g.threads();
      const double dt = 1.0 / rate(team, wall);
      wall += dt;
      seconds_on[team] += dt;
      ++step;
      ++steps;
      g.record_step(dt, step);
    }
    return steps;
  }
};

ThreadGovernor make(int max_threads) {
  ThreadGovernor g;
  g.reset(max_threads, ThreadGovernor::Options{});
  return g;
}

}  // namespace

TEST(ThreadGovernor, OneCoreNeverChangesAnything) {
  ThreadGovernor g = make(1);
  EXPECT_FALSE(g.active());
  Machine m([](int, double) { return 1000.0; });
  m.run(g, 30);
  EXPECT_EQ(g.threads(), 1);
  EXPECT_EQ(g.probes(), 0);
  EXPECT_TRUE(g.pop_log().empty());
}

TEST(ThreadGovernor, IdleMachineSettlesOnTheFasterTeamAndLosesUnderTwoPercent) {
  ThreadGovernor g = make(2);
  Machine m([](int t, double) { return t == 2 ? 9000.0 : 5000.0; });
  m.run(g, 2.0);
  EXPECT_EQ(g.chosen(), 2);
  const long steps = m.run(g, 120.0);
  // Probes on one thread are rare once the choice is confirmed.
  EXPECT_GT(steps / 120.0, 0.98 * 9000.0);
  const auto log = g.pop_log();
  ASSERT_EQ(log.size(), 1u);  // the one switch 1 -> 2
  EXPECT_NE(log[0].find("1 -> 2"), std::string::npos) << log[0];
  EXPECT_TRUE(g.pop_log().empty());  // popped
}

TEST(ThreadGovernor, BusyCoreKeepsOneThreadAndLosesUnderTwoPercent) {
  // Another program on one core: two threads wait at every barrier (50 steps/s).
  ThreadGovernor g = make(2);
  Machine m([](int t, double) { return t == 2 ? 50.0 : 5000.0; });
  const long steps = m.run(g, 120.0);
  EXPECT_EQ(g.chosen(), 1);
  EXPECT_GT(steps / 120.0, 0.98 * 5000.0);
  // Every probe on two threads was cut short after its first step (20 ms, not a 0.25 s epoch).
  EXPECT_LT(m.seconds_on[2], 0.03 * g.probes() + 1e-9);
  EXPECT_GE(g.probes(), 3);
  const auto log = g.pop_log();
  ASSERT_EQ(log.size(), 1u);  // the first decision: keeps 1
  EXPECT_NE(log[0].find("keeps 1"), std::string::npos) << log[0];
}

TEST(ThreadGovernor, FollowsALoadThatComesAndGoes) {
  // Idle for 30 s, a competing program from 30 s to 90 s, idle again after.
  ThreadGovernor g = make(2);
  Machine m([](int t, double w) {
    const bool busy = w >= 30.0 && w < 90.0;
    if (t == 1) return busy ? 4500.0 : 5000.0;
    return busy ? 60.0 : 9000.0;
  });
  m.run(g, 30.0);
  EXPECT_EQ(g.chosen(), 2);
  m.run(g, 1.0);  // the rate drop triggers a probe at once
  EXPECT_EQ(g.chosen(), 1);
  m.run(g, 59.0);
  EXPECT_EQ(g.chosen(), 1);
  // Back to two threads within the longest probe interval (120 epochs of 0.25 s) and a bit.
  m.run(g, 35.0);
  EXPECT_EQ(g.chosen(), 2);
  const auto log = g.pop_log();
  ASSERT_EQ(log.size(), 3u);
  EXPECT_NE(log[1].find("2 -> 1"), std::string::npos) << log[1];
  EXPECT_NE(log[2].find("1 -> 2"), std::string::npos) << log[2];
}

TEST(ThreadGovernor, ClimbsToTheBestOfSeveralTeamSizes) {
  // Four cores, one of them busy: three threads are best, four are slow.
  ThreadGovernor g = make(4);
  const double rates[] = {0, 1000, 1900, 2700, 40};
  Machine m([&](int t, double) { return rates[t]; });
  m.run(g, 10.0);
  EXPECT_EQ(g.chosen(), 3);
  m.run(g, 100.0);
  EXPECT_EQ(g.chosen(), 3);
}

TEST(ThreadGovernor, SwitchMarginZeroSwitchesAtEveryProbe) {
  // The setting the determinism test uses to change the team size as often as possible.
  ThreadGovernor g = make(2);
  g.options.switch_margin = 0;
  g.options.epoch_seconds = 0;
  g.options.min_epoch_steps = 1;
  Machine m([](int, double) { return 1000.0; });
  m.run(g, 0.1);  // 100 steps: a switch, then (no team beyond 2) four epochs before the next probe
  EXPECT_GE(g.switches(), 15);
}
