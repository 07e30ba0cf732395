// Contact modes, the minimum-swing rule, schedules and fixed gaits.
#include <gtest/gtest.h>

#include <set>

#include "legged/model/contact.hpp"
#include "legged/gait/fixed_gait.hpp"

namespace {

using legged::ContactMode;
using legged::ContactSchedule;
using legged::FixedGait;
using legged::MinSwingRule;
using legged::SwingClock;

TEST(ContactMode, Bits) {
  const auto m = ContactMode::parse("1011");
  EXPECT_TRUE(m.stance(0));
  EXPECT_FALSE(m.stance(1));
  EXPECT_EQ(m.stance_count(), 3);
  EXPECT_EQ(m.str(), "1011");
  EXPECT_EQ(ContactMode::all_stance(4).bits(), 0b1111);
  EXPECT_EQ(m.with(1, true), ContactMode::all_stance(4));
  EXPECT_THROW(ContactMode::parse("10x1"), std::invalid_argument);
  EXPECT_THROW(ContactMode(0b10000, 4), std::invalid_argument);
}

TEST(MinSwing, FromStandingEveryModeIsAllowed) {
  std::vector<ContactMode> out;
  MinSwingRule{0.2}.feasible(SwingClock::standing(4), out);
  EXPECT_EQ(out.size(), 16u);
}

TEST(MinSwing, ALegThatLiftedStaysUpForTheMinimumTime) {
  const MinSwingRule rule{0.2};
  const double dt = 0.1;
  // Leg 0 lifts: after 0.1 s in the air it may not land; after 0.2 s it may.
  SwingClock c = SwingClock::standing(4).after(ContactMode::parse("0111"), dt);
  EXPECT_DOUBLE_EQ(c.air_time[0], 0.1);
  EXPECT_FALSE(rule.allows(c, ContactMode::parse("1111")));
  EXPECT_TRUE(rule.allows(c, ContactMode::parse("0111")));
  EXPECT_TRUE(rule.allows(c, ContactMode::parse("0000")));  // others may lift
  std::vector<ContactMode> out;
  rule.feasible(c, out);
  EXPECT_EQ(out.size(), 8u);  // leg 0 forced up, three legs free
  for (const auto& m : out) EXPECT_FALSE(m.stance(0));
  c = c.after(ContactMode::parse("0111"), dt);
  EXPECT_TRUE(rule.allows(c, ContactMode::parse("1111")));
}

TEST(MinSwing, AirTimeAtPlanStartCounts) {
  const MinSwingRule rule{0.2};
  // A leg that has been up 0.15 s when the plan starts must stay up one more
  // 0.1 s step, one up 0.25 s may land at once.
  SwingClock c{ContactMode::parse("0011"), {0.15, 0.25, 0, 0, 0, 0}};
  EXPECT_FALSE(rule.allows(c, ContactMode::parse("1011")));
  EXPECT_TRUE(rule.allows(c, ContactMode::parse("0111")));
  EXPECT_TRUE(rule.allows(c, {ContactMode::parse("0011"), ContactMode::parse("1111")}, 0.1));
  EXPECT_FALSE(rule.allows(c, {ContactMode::parse("1111")}, 0.1));
}

TEST(Schedule, ResamplesTheTreeGridOntoTheMpcGrid) {
  ContactSchedule coarse{0.1, {ContactMode::parse("1111"), ContactMode::parse("1001"), ContactMode::parse("0110")}};
  const auto fine = coarse.resampled(0.02, 20);
  ASSERT_EQ(fine.modes.size(), 20u);
  for (int k = 0; k < 5; ++k) EXPECT_EQ(fine.modes[static_cast<std::size_t>(k)].str(), "1111") << k;
  for (int k = 5; k < 10; ++k) EXPECT_EQ(fine.modes[static_cast<std::size_t>(k)].str(), "1001") << k;
  for (int k = 10; k < 20; ++k) EXPECT_EQ(fine.modes[static_cast<std::size_t>(k)].str(), "0110") << k;  // last holds
  EXPECT_DOUBLE_EQ(coarse.duration(), 0.3);
}

legged::RobotModel quadruped() { return legged::RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/quadruped.ini"); }

TEST(FixedGait, TrotMovesDiagonalPairsTogether) {
  const auto g = FixedGait::named("trot", quadruped(), 0.5);
  // FL(0) with RR(3), FR(1) with RL(2).
  EXPECT_EQ(g.mode_at(0.0).str(), "1001");
  EXPECT_EQ(g.mode_at(0.3).str(), "0110");
  const auto s = g.schedule(0.0, 0.05, 20);  // two periods
  int stance_steps = 0;
  for (const auto& m : s.modes) stance_steps += m.stance(0);
  EXPECT_EQ(stance_steps, 10);  // duty 0.5
  // 0.25 s swing phases obey the 0.2 s rule.
  EXPECT_TRUE(MinSwingRule{0.2}.allows(SwingClock::standing(4), g.schedule(0.0, 0.05, 40).modes, 0.05));
}

TEST(FixedGait, NamedGaitsForEveryLayout) {
  const auto q = quadruped();
  EXPECT_EQ(FixedGait::named("pace", q).mode_at(0.0).str(), "1010");
  EXPECT_EQ(FixedGait::named("bound", q).mode_at(0.0).str(), "1100");
  EXPECT_EQ(FixedGait::named("pronk", q).mode_at(0.0).str(), "1111");
  EXPECT_EQ(FixedGait::named("pronk", q).mode_at(0.3).str(), "0000");
  for (double t = 0; t < 2; t += 0.05) EXPECT_EQ(FixedGait::named("stand", q).mode_at(t).str(), "1111");
  // Walk: three legs down at any time, each leg lifts once per period.
  const auto walk = FixedGait::named("walk", q, 1.0);
  std::set<int> lifted;
  for (double t = 0; t < 1.0; t += 0.01) {
    const auto m = walk.mode_at(t);
    EXPECT_EQ(m.stance_count(), 3) << t;
    for (int i = 0; i < 4; ++i)
      if (!m.stance(i)) lifted.insert(i);
  }
  EXPECT_EQ(lifted.size(), 4u);
  const auto tripod = legged::RobotModel::from_file(MCTS_GAIT_CONFIG_DIR "/tripod.ini");
  EXPECT_EQ(FixedGait::named("trot", tripod).offsets.size(), 3u);
  EXPECT_THROW(FixedGait::named("gallop", q), std::invalid_argument);
}

}  // namespace
