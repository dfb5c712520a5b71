#pragma once
// The agent node: the DDS shell around one JointController (jointnet-agent's body).
#include <cstdint>
#include <optional>
#include <string>

#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/realtime.hpp"
#include "jointnet/dds/shutdown.hpp"

namespace jointnet::agents {

struct AgentOptions {
  std::uint16_t joint = 0;         // 1..n
  std::optional<int> domain;       // else $JOINTNET_DOMAIN, else 0
  std::string qos_file;            // else find_qos_file()
  std::string profile = dds::kDefaultParticipantProfile;
  int status_period_ms = 100;      // periodic AgentStatus (also sent on every change)
  int test_delay_us = 0;           // test hook: extra busy compute time per tick
  bool quiet = false;              // no per-event log lines (errors are still logged)
  dds::ImpairmentSpec impairment;  // --impair: delay/jitter/loss on the readers it selects
  dds::RealtimeOptions realtime;   // applied by run_agent before any DDS thread; outcome logged
};

/// Runs the agent until `stop` fires (SIGINT/SIGTERM via dds::ShutdownSignal). Returns the exit
/// code. Throws std::exception on startup errors (bad QoS file, no participant).
int run_agent(const AgentOptions& options, dds::Notifier& wake,
              const dds::ShutdownSignal& shutdown);

}  // namespace jointnet::agents
