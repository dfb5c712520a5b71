#pragma once
/// The command-line options of the real-time hygiene (jointnet/dds/realtime.hpp), shared by every
/// node executable (jointnet-plant, jointnet-agent, jointnet-pingpong) so they spell them alike.
/// Header-only: CLI11 is header-only and only the executables include this.

#include <CLI/CLI.hpp>

#include <stdexcept>
#include <string>

#include "jointnet/dds/realtime.hpp"

namespace jointnet::dds {

/// Adds --rt-priority N (SCHED_FIFO 1..99, 0 = off), --cpus LIST (checked while parsing) and
/// --mlockall to `app`, filling `options`.
inline void add_realtime_options(CLI::App& app, RealtimeOptions& options) {
  app.add_option("--rt-priority", options.rt_priority,
                 "SCHED_FIFO priority 1..99 for this process (0: off); reported, not fatal if refused")
      ->check(CLI::Range(0, 99));
  app.add_option("--cpus", options.cpus, "CPU affinity list, e.g. 0 or 0,1 or 0-1")
      ->check(CLI::Validator(
          [](std::string& list) {
            try {
              parse_cpu_list(list);
              return std::string();
            } catch (const std::invalid_argument& e) {
              return std::string(e.what());
            }
          },
          "CPU LIST"));
  app.add_flag("--mlockall", options.mlockall, "lock all memory (mlockall); reported if refused");
}

}  // namespace jointnet::dds
