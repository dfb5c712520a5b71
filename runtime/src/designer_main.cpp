// jointnet-designer [--gains FILE | design now] [--robot YAML] [--domain D] ...
// Publishes every joint's gains (RELIABLE, TRANSIENT_LOCAL) and stays up for late agents and as
// the coordinator of live gain swaps (`jointnet swap`; see designer_node.hpp).
#include <iostream>

#include <CLI/CLI.hpp>

#include "jointnet/runtime/designer_node.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "jointnet-designer: publishes the joints' gains (a gains file or a fresh "
      "decentralized LMI-LQR design), stays up and coordinates live gain swaps"};
  jointnet::runtime::DesignerNodeOptions o;
  o.robot = JOINTNET_DEFAULT_ROBOT;
  app.add_option("--robot", o.robot, "robot description (YAML naming its URDF)")
      ->capture_default_str();
  app.add_option("--gains", o.gains_file,
                 "gains file (jointnet-gains-1 YAML); default: design now");
  app.add_option("--write-gains", o.write_gains, "save the designed gains to this file");
  app.add_option("--feedforward", o.feedforward, "feedforward factor f (u_ff = f Kpm r)")
      ->capture_default_str();
  app.add_option("--version", o.version, "gains version (> 0)")->capture_default_str();
  app.add_option("--activation-tick", o.activation_tick, "tick at which the gains take effect");
  app.add_option("--domain", o.domain, "DDS domain id (default $JOINTNET_DOMAIN or 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--qos-file", o.qos_file, "QoS profile XML");
  app.add_option("--profile", o.profile,
                 "participant profile (default: jointnet_coordinator if the QoS file has it, else "
                 "jointnet_default)");
  app.add_option("--exit-after-ack-ms", o.exit_after_ack_ms,
                 "exit 0 once every agent runs the gains (exit 2 after this long); 0: stay up")
      ->check(CLI::Range(0, 3600000));
  app.add_option("--lead-ticks", o.default_lead_ticks,
                 "swaps: activation tick = the loop's current tick + this many periods")
      ->check(CLI::Range(1, 1000000))->capture_default_str();
  app.add_option("--stage-timeout-ms", o.default_stage_timeout_ms,
                 "swaps: every agent must report the new version staged within this, else abort")
      ->check(CLI::Range(1, 600000))->capture_default_str();
  app.add_option("--confirm-timeout-ms", o.confirm_timeout_ms,
                 "swaps: after the activation tick, wait this long for every agent to confirm")
      ->check(CLI::Range(1, 600000))->capture_default_str();
  app.add_flag("--quiet", o.quiet, "log only errors");
  CLI11_PARSE(app, argc, argv);
  try {
    jointnet::dds::Notifier wake;
    jointnet::dds::ShutdownSignal shutdown(wake);
    return jointnet::runtime::run_designer_node(o, wake, shutdown);
  } catch (const std::exception& e) {
    std::cerr << "jointnet-designer: error: " << e.what() << "\n";
    return 1;
  }
}
