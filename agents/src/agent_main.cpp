// jointnet-agent --joint i [--domain D] [--qos-file F] [--profile P] ...
// One process, one DDS participant, one joint: reads its joint's state, gains and reference,
// runs the JointController, publishes the command of every tick and its AgentStatus.
#include <iostream>

#include <CLI/CLI.hpp>

#include "agent_node.hpp"
#include "jointnet/dds/realtime_cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"jointnet-agent: the decentralized controller of one joint, as a DDS participant"};
  jointnet::agents::AgentOptions o;
  app.add_option("--joint", o.joint, "joint id (1..n)")->required()->check(CLI::Range(1, 65535));
  app.add_option("--domain", o.domain, "DDS domain id (default $JOINTNET_DOMAIN or 0)")
      ->check(CLI::Range(0, 232));
  app.add_option("--qos-file", o.qos_file,
                 "QoS profile XML (default $JOINTNET_QOS_FILE, else deploy/qos/jointnet_qos.xml)");
  app.add_option("--profile", o.profile, "participant profile (jointnet_default, udp_only, shm_only)");
  app.add_option("--status-period-ms", o.status_period_ms, "AgentStatus period (ms)")
      ->check(CLI::Range(1, 60000));
  app.add_option("--test-delay-us", o.test_delay_us,
                 "test hook: busy-wait this long after each state is received (us)")
      ->check(CLI::Range(0, 1000000));
  bool no_filter = false;  // kept so that existing launch lines still parse
  app.add_flag("--no-content-filter", no_filter,
               "no effect (kept for compatibility): the agent reads its joint's own topics, "
               "no content filter, and drops samples of other joints in code");
  app.add_flag("--quiet", o.quiet, "log only errors");
  std::string impair;
  app.add_option("--impair", impair,
                 "inject delay/jitter/loss into this agent's readers, e.g. "
                 "delay=2ms,jitter=0.5ms,loss=1%[,dist=normal][,seed=N][,order=free][,topic=state]"
                 " (idl/include/jointnet/dds/impairment.hpp)");
  jointnet::dds::add_realtime_options(app, o.realtime);
  CLI11_PARSE(app, argc, argv);
  try {
    o.impairment = jointnet::dds::parse_impairment(impair, "--impair");
    jointnet::dds::Notifier wake;
    jointnet::dds::ShutdownSignal shutdown(wake);  // before any DDS thread exists
    return jointnet::agents::run_agent(o, wake, shutdown);
  } catch (const std::exception& e) {
    std::cerr << "jointnet-agent: error: " << e.what() << "\n";
    return 1;
  }
}
