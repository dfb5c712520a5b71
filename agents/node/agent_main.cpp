// jointnet-agent --joint i [--domain D] [--qos-file F] [--profile P] ...
// One process, one DDS participant, one joint: reads its joint's state, gains and reference,
// runs the JointController through the AgentIntake (intake.hpp), publishes the command of every
// tick and its AgentStatus.
#include <CLI/CLI.hpp>
#include <string>

#include "agent_node.hpp"
#include "jointnet/node/options.hpp"

int main(int argc, char** argv) {
  CLI::App app{"jointnet-agent: the decentralized controller of one joint, as a DDS participant"};
  jointnet::agents::AgentOptions o;
  app.add_option("--joint", o.joint, "joint id (1..n)")->required()->check(CLI::Range(1, 65535));
  jointnet::node::add_node_options(app, o.node);
  app.add_option("--status-period-ms", o.status_period_ms, "AgentStatus period (ms)")
      ->check(CLI::Range(1, 60000));
  app.add_option("--test-delay-us", o.test_delay_us,
                 "test hook: busy-wait this long after each state is received (us)")
      ->check(CLI::Range(0, 1000000));
  std::string compute_in = "listener";
  app.add_option("--compute-in", compute_in,
                 "where each command is computed: listener (in the DDS thread that delivers the "
                 "state, the default: no thread hand-off) or node (queued for the node's thread)")
      ->check(CLI::IsMember({"listener", "node"}));
  bool no_filter = false;  // kept so that existing launch lines still parse
  app.add_flag("--no-content-filter", no_filter,
               "no effect (kept for compatibility): the agent reads its joint's own topics, "
               "no content filter, and drops samples of other joints in code");
  if (const auto rc = jointnet::node::parse_command_line(app, argc, argv)) return *rc;
  o.compute_in_listener = compute_in == "listener";
  return jointnet::node::run_main("jointnet-agent", [&] {
    jointnet::dds::Notifier wake;
    jointnet::node::ShutdownSignal shutdown(wake);  // before any DDS thread exists
    return jointnet::agents::run_agent(o, wake, shutdown);
  });
}
