// The library's robot loop (legged::RobotLoop), without a simulator: a
// controller on a fixed gait fed a standing robot's measurement.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "legged/control/robot_loop.hpp"
#include "legged/model/settings_error.hpp"

namespace {

using namespace legged;

RobotLoopSettings at_rate(double rate) {
  RobotLoopSettings s;
  s.rate = rate;
  return s;
}

RobotModel quadruped() { return RobotModel::from_file(std::string(MCTS_GAIT_CONFIG_DIR) + "/quadruped.ini"); }

struct Standing {
  RobotModel robot = quadruped();
  BodyState body = standing_state(robot);
  long ticks = 0;
  // A lockstep controller that stands.
  Controller standing_controller() const {
    ControllerSettings s;
    s.timing.mode = Timing::lockstep;
    return Controller(robot, s, fixed_gait_source(FixedGait::named("stand", robot), s));
  }
  void read(Measurement& m) {
    m.time = 1e-3 * static_cast<double>(ticks);
    m.body = body;
  }
};

TEST(RobotLoop, RunsTheTicksReadUpdateWriteInOrder) {
  const RobotModel robot = quadruped();
  ControllerSettings s;
  s.timing.mode = Timing::instant;  // each solve taken up in the tick that starts it
  Controller c(robot, s, fixed_gait_source(FixedGait::named("trot", robot), s));
  Standing r;
  RobotLoop loop(at_rate(0));
  long writes = 0;
  const LoopStats& st = loop.run(
      c, [&](Measurement& m) { r.read(m); },
      [&](const JointTorques& tau, double update) {
        EXPECT_GE(update, 0.0);
        EXPECT_EQ(loop.measurement().time, 1e-3 * static_cast<double>(r.ticks));  // this tick's measurement
        for (const auto& t : tau) EXPECT_TRUE(t.allFinite());
        ++r.ticks;
        ++writes;
      },
      200);
  EXPECT_EQ(st.ticks, 200u);
  EXPECT_EQ(writes, 200);
  EXPECT_EQ(st.update.count(), 200u);
  EXPECT_EQ(st.overruns, 0u);
  EXPECT_EQ(c.status().mpc_solves, 10u);  // one every 20 ms
}

TEST(RobotLoop, AWriteThatSaysStopEndsTheLoopAndSoDoesTheStopToken) {
  Standing r;
  Controller c = r.standing_controller();
  RobotLoop loop(at_rate(0));
  EXPECT_EQ(
      loop.run(
              c, [&](Measurement& m) { r.read(m); }, [&](const JointTorques&, double) { return ++r.ticks < 7; }, 1000)
          .ticks,
      7u);
  std::stop_source stop;
  stop.request_stop();
  EXPECT_EQ(loop.run(
                    c, [&](Measurement& m) { r.read(m); }, [&](const JointTorques&, double) {}, 0, stop.get_token())
                .ticks,
            0u);
}

TEST(RobotLoop, PacesTicksAtItsRate) {
  Standing r;
  Controller c = r.standing_controller();
  RobotLoop loop(at_rate(500));  // 2 ms a tick
  const auto t0 = std::chrono::steady_clock::now();
  const LoopStats& st = loop.run(
      c, [&](Measurement& m) { r.read(m); }, [&](const JointTorques&, double) { ++r.ticks; }, 26);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Tick k begins no earlier than k periods after the first: 25 periods at least.
  EXPECT_GE(elapsed, 0.050);
  EXPECT_EQ(st.lateness.count(), 26u);
  EXPECT_GE(st.lateness.quantile(0.0), 0.0);
}

// The probe busy-waits the whole wait between ticks and watches it; the
// ticks' CPU time is counted beside their wall time and cannot exceed the
// window it is read over by more than the clock's own reads.
TEST(RobotLoop, TheProbeWatchesTheWaitsAndEveryTickHasItsCpuTime) {
  Standing r;
  Controller c = r.standing_controller();
  RobotLoopSettings s = at_rate(500);
  s.probe = true;
  RobotLoop loop(s);
  const LoopStats& st = loop.run(
      c, [&](Measurement& m) { r.read(m); }, [&](const JointTorques&, double) { ++r.ticks; }, 26);
  // 25 waits of 2 ms less the ticks' own time (slow under a sanitizer),
  // all watched, and no more than the 50 ms they span.
  EXPECT_GT(st.probe_time, 0.020);
  EXPECT_LT(st.probe_time, 0.055);
  EXPECT_EQ(st.update.count(), 26u);
#ifdef __linux__
  EXPECT_EQ(st.update_cpu.count(), 26u);
  EXPECT_GT(st.update_cpu.max(), 0.0);
#endif
  // Without the probe nothing is watched.
  RobotLoop quiet(at_rate(500));
  EXPECT_EQ(quiet
                .run(
                    c, [&](Measurement& m) { r.read(m); }, [&](const JointTorques&, double) {}, 3)
                .probe_time,
            0.0);
}

TEST(ThreadCpuTime, AdvancesWithWorkAndNotWithSleep) {
#ifdef __linux__
  const double c0 = thread_cpu_time();
  // 20 ms of sleep: (almost) no CPU time.
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  const double slept = thread_cpu_time() - c0;
  EXPECT_LT(slept, 0.010);
  // 20 ms of spinning: about that much (less where the machine takes some).
  const double c1 = thread_cpu_time();
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(20);
  while (std::chrono::steady_clock::now() < until) {
  }
  const double spun = thread_cpu_time() - c1;
  EXPECT_GT(spun, 0.002);
  EXPECT_LT(spun, 0.030);
#else
  EXPECT_TRUE(std::isnan(thread_cpu_time()));
#endif
}

TEST(RobotLoop, BadSettingsNameTheirField) {
  try {
    RobotLoop loop(at_rate(-1));
    FAIL();
  } catch (const SettingsError& e) {
    EXPECT_EQ(e.field(), "RobotLoopSettings::rate");
  }
  try {
    RobotLoopSettings bad = at_rate(1000);
    bad.loop.cpu = -2;
    RobotLoop loop(bad);
    FAIL();
  } catch (const SettingsError& e) {
    EXPECT_EQ(e.field(), "RobotLoopSettings::loop");
  }
  try {
    RobotLoopSettings bad = at_rate(1000);
    bad.loop.priority = 100;
    RobotLoop loop(bad);
    FAIL();
  } catch (const SettingsError& e) {
    EXPECT_EQ(e.field(), "RobotLoopSettings::loop");
  }
}

TEST(LatencyHistogram, QuantilesToTheMicrosecondAndAnExactMaximum) {
  LatencyHistogram h;
  EXPECT_EQ(h.quantile(0.5), 0.0);
  for (int us = 1; us <= 100; ++us) h.add(us * 1e-6 - 0.5e-6);  // 0.5, 1.5, ... 99.5 us
  EXPECT_EQ(h.count(), 100u);
  EXPECT_NEAR(h.quantile(0.5), 50e-6, 1e-12);
  EXPECT_NEAR(h.quantile(0.99), 99e-6, 1e-12);
  EXPECT_NEAR(h.max(), 99.5e-6, 1e-15);
  EXPECT_NEAR(h.quantile(1.0), 99.5e-6, 1e-15);  // the top bin's edge is past the maximum: the maximum
  EXPECT_EQ(h.count_at_least(0.0), 100u);
  EXPECT_EQ(h.count_at_least(50e-6), 50u);  // 50.5 .. 99.5 us
  EXPECT_EQ(h.count_at_least(1.0), 0u);
  h.add(1.0);  // beyond the last bin: counted there, the maximum exact
  EXPECT_EQ(h.count_at_least(1.0), 1u);
  EXPECT_EQ(h.max(), 1.0);
  EXPECT_EQ(h.quantile(1.0), 1.0);
}

}  // namespace
