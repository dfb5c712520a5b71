// `jointnet bench latency`: loop and per-hop latency beside a same-run ping-pong floor
// (jointnet/deploy/experiments/latency_bench.hpp). `bench delay`: bench_delay_command.cpp.
#include <iostream>
#include <memory>
#include <optional>

#include "commands.hpp"
#include "design_options.hpp"
#include "jointnet/deploy/experiments/latency_bench.hpp"
#include "jointnet/deploy/placement/netns.hpp"
#include "jointnet/error.hpp"

namespace jointnet::cli {

void add_bench_command(CLI::App& app, ExitCode& exit_code) {
  auto* bench = app.add_subcommand("bench", "measurement experiments on the running system");
  bench->require_subcommand(1);
  auto* latency = bench->add_subcommand(
      "latency",
      "loop and per-hop latency, tick jitter and losses at 1 kHz, beside a same-run "
      "Fast DDS ping-pong floor");
  auto o = std::make_shared<deploy::LatencyBenchOptions>();
  latency
      ->add_option("--transport", o->transport,
                   "udp (default: the nodes' default profile, UDP loopback) | shm | datasharing")
      ->check(CLI::IsMember({"shm", "udp", "datasharing"}))
      ->capture_default_str();
  latency
      ->add_option("--reliability", o->reliability,
                   "reliable | best-effort (state and command topics)")
      ->check(CLI::IsMember({"reliable", "best-effort"}))
      ->capture_default_str();
  latency->add_option("--duration", o->duration_s, "realtime run length (s)")
      ->capture_default_str();
  latency->add_option("--out", o->out, "output folder")->capture_default_str();
  latency->add_option("--domain", o->domain,
                      "DDS domain id (default $JOINTNET_DOMAIN, else 100 + pid % 100)");
  latency
      ->add_option(
          "--robot", o->robot,
          "robot description (default: the compact arm), or chain:N (a synthetic N-joint chain)")
      ->transform(robot_spec());
  latency
      ->add_option("--experiment", o->experiment,
                   "what the arm does meanwhile: step, sine or a .yaml")
      ->capture_default_str();
  latency
      ->add_option("--rt-priority", o->realtime.rt_priority,
                   "SCHED_FIFO priority of plant, agents and ping-pong (0: off; needs root)")
      ->capture_default_str();
  latency->add_option("--cpus", o->realtime.cpus,
                      "CPU affinity of plant, agents and ping-pong, e.g. 0-1");
  latency->add_flag("--mlockall", o->realtime.mlockall, "mlockall in plant, agents and ping-pong");
  latency->add_option("--pingpong-count", o->pingpong_count, "measured ping-pong round trips")
      ->check(CLI::Range(10, 10000000))
      ->capture_default_str();
  latency->add_option("--integrator", o->integrator,
                      "the plant's integrator: cvode (the default) | arkode-erk");
  latency->add_option("--slow-agent", o->slow_agent,
                      "test hook JOINT:US: that agent busy-waits US microseconds per tick");
  latency
      ->add_option("--secure", o->secure,
                   "DDS-Security for every node and the ping-pong, with the files of this "
                   "`jointnet security init` directory")
      ->check(CLI::ExistingDirectory);
  latency->add_flag("--no-plots", o->no_plots, "skip the PNGs");
  latency->add_flag("--quiet", o->quiet, "no progress output");
  designer::add_design_options(*latency, o->design);
  auto placement = std::make_shared<std::string>();
  auto* transport = latency->get_option("--transport");
  latency->add_option("--deploy", *placement,
                      "on this placement's deployment (deploy/placements/*.yaml): its profile "
                      "(UDP between namespaces), the floor between the plant's and agent 1's "
                      "namespaces");
  latency->callback([o, placement, transport] {
    std::optional<deploy::DeploymentRun> placed;  // before any thread or participant
    if (!placement->empty()) {
      if (transport->count() > 0 && o->transport != "udp")
        throw ConfigError("--transport " + o->transport +
                          " with --deploy: between namespaces the transport is udp");
      o->transport = "udp";
      deploy::LaunchOptions launch;
      placed.emplace(*placement, launch, o->out / "logs");
      o->deploy_profile = launch.nodes.profile;
      o->node_command = launch.node_command;
    }
    const deploy::LatencyBenchResult r = deploy::run_latency_bench(*o);
    deploy::print_latency_table(std::cout, r.report);
    std::cout << "wrote " << r.json_path.string()
              << (r.plots.empty() ? std::string()
                                  : " and " + std::to_string(r.plots.size()) + " plots")
              << "\n";
  });
  add_bench_delay_command(*bench, exit_code);
  add_bench_soak_command(*bench, exit_code);
}

}  // namespace jointnet::cli
