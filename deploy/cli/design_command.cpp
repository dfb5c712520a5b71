// Placeholder until the designer lands (issue 3): registers `jointnet design`, which refuses to run.
#include <stdexcept>

#include "commands.hpp"

namespace jointnet::cli {

void add_design_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("design", "design gains (not built yet)");
  cmd->callback([] { throw std::runtime_error("jointnet design is not implemented yet"); });
}

}  // namespace jointnet::cli
