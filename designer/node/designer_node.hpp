#pragma once
/// The designer node (`jointnet-designer`): one DDS participant that publishes every joint's
/// gains (from a gains file or a fresh decentralized design) on the RELIABLE + TRANSIENT_LOCAL
/// gains topics, then stays up as the coordinator of live gain swaps (issue 5) and so that agents
/// that start (or restart) later still get the active set.
///
/// A thin shell: the protocol is jointnet/designer/swap/coordinator.hpp (SwapCoordinator, a
/// transport-free core); this node builds the participant and endpoints from node::NodeOptions,
/// feeds the core the statuses and requests its readers take and the time, and executes the
/// actions it returns on its writers. The protocol, topics and QoS: idl/PROTOCOL.md.
#include <cstdint>
#include <string>

#include "jointnet/dds/participant.hpp"
#include "jointnet/designer/gain_source.hpp"
#include "jointnet/node/options.hpp"
#include "jointnet/node/shutdown.hpp"

namespace jointnet::designer {

/// The participant profile the node prefers (when the QoS file has it and --profile is not
/// given): jointnet_default with 50 ms announcements, so swap clients discover the node fast.
inline constexpr const char* kCoordinatorProfile = "jointnet_coordinator";

struct DesignerNodeOptions {
  std::string robot;       ///< robot YAML (its design: section gives the weights)
  std::string gains_file;  ///< jointnet-gains-1 YAML; empty: design now
  /// How "design now" designs (--design-method and the structured-h2 options, as every command
  /// that designs); only the default with a gains file.
  DesignChoice design{};
  std::string write_gains;            ///< also save the design's gains here (empty: no)
  double feedforward = 0.0;           ///< f: u_ff = f Kpm r (the paper's experiments: 0.25)
  std::uint32_t version = 1;          ///< gains version of the initial set (> 0)
  std::uint64_t activation_tick = 0;  ///< of the initial set (0: at once)
  /// Domain, QoS file, --quiet. Participant profile: node.profile if set, else
  /// kCoordinatorProfile if the QoS file has it, else jointnet_default.
  node::NodeOptions node;
  /// > 0: exit once every agent reports `version` active (ExitCode::kOk), or after this long
  /// (ExitCode::kNotDiscovered); 0: stay up until a signal (ms).
  int exit_after_ack_ms = 0;
  /// Swap activation = current tick + the lead (periods): this fixed lead if > 0, else (0, the
  /// default) sized per swap (SwapCoordinatorConfig::default_lead_ticks).
  std::uint32_t default_lead_ticks = 0;
  double lead_margin = 2.0;             ///< a sized lead covers this × the delivery time (>= 1)
  std::uint32_t lead_floor_ticks = 3;   ///< a sized lead is at least this (periods)
  int default_stage_timeout_ms = 1000;  ///< every agent must stage within this (ms)
  int confirm_timeout_ms = 3000;     ///< after the activation tick is due, wait this long for every
                                     ///  agent to report the new version active (ms)
  int commit_ack_timeout_ms = 1000;  ///< wait this long for the agents to acknowledge a commit
  /// Listen this long at start-up before publishing anything (ms): a restarted designer adopts
  /// the set the agents run; the starting set is published only when no agent runs anything.
  /// 0: publish the starting set at once.
  int listen_ms = 2000;
};

/// Runs the node until a signal (or, with exit_after_ack_ms, until every agent acknowledged).
/// Returns the exit code (jointnet::ExitCode): kOk; kNotDiscovered when exit_after_ack_ms passed
/// first; kInterrupted on a signal before every agent acknowledged with exit_after_ack_ms set.
/// Throws jointnet::ConfigError on bad input (robot, gains file, options: the file, field and
/// value named), jointnet::Error from the design, jointnet::Error from DDS (QoS file, a
/// refused write).
int run_designer_node(const DesignerNodeOptions& options, dds::Notifier& wake,
                      const node::ShutdownSignal& shutdown);

}  // namespace jointnet::designer
