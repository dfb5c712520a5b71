// `jointnet bench delay`: SCAFFOLD (issue 6 in progress). Replaced by the delay sweep.
#include <stdexcept>

#include "commands.hpp"

namespace jointnet::cli {

void add_bench_delay_command(CLI::App& bench) {
  auto* cmd = bench.add_subcommand("delay", "injected-delay sweep (not built yet)");
  cmd->callback([] { throw std::runtime_error("jointnet bench delay is not built yet (issue 6)"); });
}

}  // namespace jointnet::cli
