// labctl hw scan|emulate|calibrate ...: the hardware layer's own commands
// (hardware/include/robustlab/hardware/commands.hpp parses their options).
#include "command.hpp"

#include "robustlab/hardware/commands.hpp"

namespace rl::cli {

void registerHardwareCommands(CLI::App& app, Context&, Commands& commands) {
  auto* hw = app.add_subcommand("hw", "the servo bus: scan, emulate, calibrate (labctl hw --help)");
  // Everything after "hw" goes to the hardware layer's parser untouched.
  hw->prefix_command();
  hw->allow_extras();
  hw->set_help_flag();
  commands.add(hw, [hw] {
    std::vector<std::string> args = {"hw"};
    for (const auto& s : hw->remaining()) args.push_back(s);
    std::vector<char*> argv;
    for (auto& s : args) argv.push_back(s.data());
    argv.push_back(nullptr);
    return hw::runHwCommand(static_cast<int>(args.size()), argv.data());
  });
}

}  // namespace rl::cli
