// jointnet-designer [--gains FILE | design now [--design-method lmi|structured-h2 ...]] [--robot
// YAML]
// [--domain D] ...
// Publishes every joint's gains (RELIABLE, TRANSIENT_LOCAL) and stays up for late agents and as
// the coordinator of live gain swaps (`jointnet swap`; the protocol: idl/PROTOCOL.md).
#include <iostream>

#include <CLI/CLI.hpp>

#include "design_options.hpp"
#include "designer_node.hpp"
#include "jointnet/paths.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "jointnet-designer: publishes the joints' gains (a gains file or a fresh "
      "decentralized design: the LMI-LQR, or structured-H2 with --design-method), stays up and "
      "coordinates live gain swaps"};
  jointnet::designer::DesignerNodeOptions o;
  app.add_option("--robot", o.robot,
                 "robot description (YAML naming its URDF; default share/jointnet/models/"
                 "compact_arm.yaml)");
  auto* gains = app.add_option("--gains", o.gains_file,
                               "gains file (jointnet-gains-1 YAML); default: design now");
  for (CLI::Option* d : jointnet::designer::add_design_options(app, o.design)) d->excludes(gains);
  app.add_option("--write-gains", o.write_gains, "save the designed gains to this file");
  app.add_option("--feedforward", o.feedforward, "feedforward factor f (u_ff = f Kpm r)")
      ->capture_default_str();
  app.add_option("--version", o.version, "gains version (> 0)")->capture_default_str();
  app.add_option("--activation-tick", o.activation_tick, "tick at which the gains take effect");
  jointnet::node::add_node_options(app, o.node,
                                   std::string(jointnet::designer::kCoordinatorProfile) +
                                       " if the QoS file has it, else jointnet_default",
                                   {.loop = false, .realtime = false, .quiet = true});
  app.add_option("--exit-after-ack-ms", o.exit_after_ack_ms,
                 "exit 0 once every agent runs the gains (exit 7, peers not discovered, after "
                 "this long); 0: stay up")
      ->check(CLI::Range(0, 3600000));
  app.add_option("--lead-ticks", o.default_lead_ticks,
                 "swaps: activation tick = the loop's current tick + this many periods; 0: "
                 "sized per swap from the measured delivery time (see --lead-margin)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  app.add_option("--lead-margin", o.lead_margin,
                 "swaps, sized lead: cover this many times the measured delivery time (stage "
                 "round trip, commit acknowledgements; doubled after each late swap)")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--lead-floor-ticks", o.lead_floor_ticks,
                 "swaps, sized lead: at least this many periods")
      ->check(CLI::Range(1, 1000000))
      ->capture_default_str();
  app.add_option("--stage-timeout-ms", o.default_stage_timeout_ms,
                 "swaps: every agent must report the new version staged within this, else abort")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  app.add_option("--confirm-timeout-ms", o.confirm_timeout_ms,
                 "swaps: after the activation tick, wait this long for every agent to confirm")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  app.add_option("--commit-ack-timeout-ms", o.commit_ack_timeout_ms,
                 "swaps: wait this long for every agent to acknowledge a commit or abort (the "
                 "node goes on taking statuses and requests meanwhile)")
      ->check(CLI::Range(1, 600000))
      ->capture_default_str();
  app.add_option("--listen-ms", o.listen_ms,
                 "at start, listen this long to the agents before publishing anything: a "
                 "restarted designer adopts the set they run (0: publish the starting set at "
                 "once)")
      ->check(CLI::Range(0, 600000))
      ->capture_default_str();
  return jointnet::node::run_main("jointnet-designer", [&] {
    // Inside run_main: a bad design option value (e.g. --design-method bogus) throws ConfigError
    // from its CLI11 callback, reported and mapped to its exit code like every other error.
    if (const auto rc = jointnet::node::parse_command_line(app, argc, argv)) return *rc;
    if (o.robot.empty()) o.robot = jointnet::default_robot_file().string();
    jointnet::dds::Notifier wake;
    jointnet::node::ShutdownSignal shutdown(wake);
    return jointnet::designer::run_designer_node(o, wake, shutdown);
  });
}
