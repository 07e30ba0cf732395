// The controller's settings as it runs them (private to the controller):
// what is "the robot's" (0, or a negative joint gain) taken from the robot,
// and the gait source checked against the MPC it feeds. The checks of the
// settings themselves, ControllerSettings::validate(), are in
// controller_settings.cpp beside these.
#pragma once

#include "legged/control/controller.hpp"
#include "legged/gait/gait_source.hpp"
#include "legged/model/robot_model.hpp"

namespace legged::detail {

// `s` with every "the robot's" value derived from `r` (its gait timing on
// the MPC's dt, its reach, the joint gains from the swing gains).
ControllerSettings resolved(const RobotModel& r, ControllerSettings s);

// *g, after checking that it can feed the MPC of `s`: its period a multiple
// of the MPC's dt, its schedules one period plus the MPC horizon long.
// Throws SettingsError naming Controller::gait, GaitSource::period or
// GaitSource::horizon.
GaitSource& checked_source(GaitSource* g, const ControllerSettings& s);

}  // namespace legged::detail
