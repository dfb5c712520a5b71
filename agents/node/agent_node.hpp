#pragma once
/// The agent node: the DDS shell around one AgentIntake (intake.hpp), the body of jointnet-agent.
#include <cstdint>

#include "jointnet/dds/participant.hpp"
#include "jointnet/node/options.hpp"
#include "jointnet/node/shutdown.hpp"

namespace jointnet::agents {

struct AgentOptions {
  std::uint16_t joint = 0;     ///< 1..n
  node::NodeOptions node;      ///< domain, QoS, impairment, real-time settings (applied by
                               ///< run_agent before any DDS thread; outcome logged), --quiet
  int status_period_ms = 100;  ///< periodic AgentStatus (ms; also sent on every change)
  int test_delay_us = 0;       ///< test hook: extra busy compute time per tick (us)
  /// Where a state's command is computed and written: in the DDS listener thread that delivers
  /// the state (true, the default: no thread hand-off on the loop's path), or in the node's own
  /// thread after a wake-up (false: `--compute-in node`, the path before issue 14, kept to
  /// measure against).
  bool compute_in_listener = true;
};

/// Runs the agent until `shutdown` fires (SIGINT/SIGTERM). Returns the exit code (0). Throws
/// std::exception on startup errors (bad QoS file, no participant).
int run_agent(const AgentOptions& options, dds::Notifier& wake,
              const node::ShutdownSignal& shutdown);

}  // namespace jointnet::agents
