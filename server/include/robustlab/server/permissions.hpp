// What a request may do: every route declares one Action (server/src/routes.cpp),
// and the guard of labd decides from it, the user and the resource.
//
// The actions follow the lab's roles (docs/api.md, "Who may do what"):
//   public_        anyone, signed in or not (health, the dashboard's files, sign-in)
//   catalogue      presets, controllers, stability conditions of a gain set
//   start_run      start a simulation run
//   read_run       watch a live run, read a stored one (series, exports, reports)
//   control_run    change a run's gains, stop it
//   delete_run     delete a run
//   start_hardware start a run on the real arm
//   read_hardware  the arm's status
//   estop          emergency stop of the arm
//   manage_users   users, classes
#pragma once

#include <string_view>

namespace rl::server {

enum class Action {
  public_,
  catalogue,
  start_run,
  read_run,
  control_run,
  delete_run,
  start_hardware,
  read_hardware,
  estop,
  manage_users,
};

// The name used in docs and error messages ("read_run").
std::string_view actionName(Action a);

}  // namespace rl::server
