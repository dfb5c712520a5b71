// `jointnet bench`: SCAFFOLD (issue 6 in progress). The parent subcommand; `bench latency` is
// replaced by the latency implementation, `bench delay` lives in bench_delay_command.cpp.
#include <stdexcept>

#include "commands.hpp"

namespace jointnet::cli {

void add_bench_command(CLI::App& app) {
  auto* bench = app.add_subcommand("bench", "measurement experiments on the running system");
  bench->require_subcommand(1);
  auto* latency = bench->add_subcommand("latency", "loop and per-hop latency (not built yet)");
  latency->callback([] { throw std::runtime_error("jointnet bench latency is not built yet (issue 6)"); });
  add_bench_delay_command(*bench);
}

}  // namespace jointnet::cli
