// EnumNames (legged/model/names.hpp): one table gives a value's name and a
// name's value; any other name is refused naming the setting and the names.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "legged/control/controller.hpp"
#include "legged/estimation/state_estimator.hpp"
#include "legged/model/names.hpp"

namespace {

using namespace legged;

enum class Colour { red, green, blue };
constexpr EnumNames<Colour, 3> colours("Paint::colour",
                                       {{{Colour::red, "red"}, {Colour::green, "green"}, {Colour::blue, "blue"}}});

TEST(EnumNames, NamesAndValuesBothWays) {
  for (Colour c : {Colour::red, Colour::green, Colour::blue}) EXPECT_EQ(colours.parse(colours.name(c)), c);
  EXPECT_STREQ(colours.name(static_cast<Colour>(7)), "unknown");
  EXPECT_EQ(colours.known(), "red, green or blue");
  static_assert(colours.name(Colour::green)[0] == 'g');  // usable at compile time
}

TEST(EnumNames, AnUnknownNameIsRefusedNamingTheFieldAndTheNames) {
  try {
    (void)colours.parse("mauve");
    FAIL() << "no error";
  } catch (const SettingsError& e) {
    EXPECT_EQ(e.field(), "Paint::colour");
    EXPECT_STREQ(e.what(), "Paint::colour: must be red, green or blue, got 'mauve'");
  }
  // A layer's own error type, constructed from "field: reason".
  constexpr EnumNames<Colour, 1, std::invalid_argument> red_only("colour", {{{Colour::red, "red"}}});
  try {
    (void)red_only.parse("");
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "colour: must be red, got ''");
  }
}

// The library's enums read back what they write.
TEST(EnumNames, TheLibrarysEnumsRoundTrip) {
  for (DriveOutput o : {DriveOutput::torque, DriveOutput::joint_pd}) EXPECT_EQ(drive_output_named(to_string(o)), o);
  using Detector = ControllerSettings::SurpriseDetector;
  for (Detector d : {Detector::prediction, Detector::command}) EXPECT_EQ(surprise_detector_named(to_string(d)), d);
  for (EstimatorFilter f : {EstimatorFilter::complementary, EstimatorFilter::invariant_ekf})
    EXPECT_EQ(estimator_filter_named(to_string(f)), f);
  try {
    (void)estimator_filter_named("ukf");
    FAIL() << "no error";
  } catch (const SettingsError& e) {
    EXPECT_EQ(e.field(), "LegKinematicEstimatorSettings::filter");
  }
}

}  // namespace
