// `jointnet swap`: SCAFFOLD (issue 5 in progress). Replaced by the swap implementation.
#include <stdexcept>

#include "commands.hpp"

namespace jointnet::cli {

void add_swap_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("swap", "swap new gains into the running system (not built yet)");
  cmd->callback([] { throw std::runtime_error("jointnet swap is not built yet (issue 5)"); });
}

}  // namespace jointnet::cli
