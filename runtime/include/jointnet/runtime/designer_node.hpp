#pragma once
/// The designer node: publishes every joint's gains (from a gains file or a fresh decentralized
/// design) on the RELIABLE + TRANSIENT_LOCAL gains topic, then stays up so that agents that start
/// (or restart) later still get them, and reports the agents' acknowledgements.
#include <cstdint>
#include <optional>
#include <string>

#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/shutdown.hpp"

namespace jointnet::runtime {

struct DesignerNodeOptions {
  std::string robot;          ///< robot YAML (its design: section gives the weights)
  std::string gains_file;     ///< jointnet-gains-1 YAML; empty: design now
  std::string write_gains;    ///< also save the design's gains here (empty: no)
  double feedforward = 0.0;   ///< f: u_ff = f Kpm r (the paper's experiments: 0.25)
  std::uint32_t version = 1;  ///< gains version (> 0)
  std::uint64_t activation_tick = 0;
  std::optional<int> domain;
  std::string qos_file;
  std::string profile = dds::kDefaultParticipantProfile;
  int exit_after_ack_ms = 0;  ///< > 0: exit once every agent reports `version` active (exit 0)
                              ///  or this time passed (exit 2); 0: stay up until a signal
  bool quiet = false;
};

/// Returns the exit code. Throws std::exception on bad input (robot, gains file, design failure,
/// QoS file) with the file, field and value named.
int run_designer_node(const DesignerNodeOptions& options, dds::Notifier& wake,
                      const dds::ShutdownSignal& shutdown);

}  // namespace jointnet::runtime
