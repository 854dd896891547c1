#include "robustlab/server/permissions.hpp"

namespace rl::server {

std::string_view actionName(Action a) {
  switch (a) {
    case Action::public_: return "public";
    case Action::catalogue: return "catalogue";
    case Action::start_run: return "start_run";
    case Action::read_run: return "read_run";
    case Action::control_run: return "control_run";
    case Action::delete_run: return "delete_run";
    case Action::start_hardware: return "start_hardware";
    case Action::read_hardware: return "read_hardware";
    case Action::estop: return "estop";
    case Action::manage_users: return "manage_users";
  }
  return "?";
}

}  // namespace rl::server
