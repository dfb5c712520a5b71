// `jointnet run --deploy` and `jointnet deploy up|down` on the netns back end, end to end: every
// node in its own network namespace on the deployment's own bridge (198.18.0.0/24), real RTPS
// over UDP through the veths, discovery through fast-discovery-server. Lockstep across the
// namespaces equals the in-process closed loop; down (and the run itself, on Ctrl-C) leaves no
// namespace, link or process; a bad placement creates nothing. DDS domains 40-43. Needs root
// (skipped with the reason otherwise).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <thread>

#include "cli_test_support.hpp"
#include "domain_cleanup.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/deploy/closed_loop/closed_loop.hpp"
#include "jointnet/deploy/experiments/experiment.hpp"
#include "jointnet/deploy/launcher/process.hpp"
#include "runtime_test_support.hpp"

namespace {

using ::testing::HasSubstr;
namespace fs = std::filesystem;
namespace cli_test = jointnet::cli_test;
using namespace std::chrono_literals;

const std::string kJointnet = JOINTNET_EXE;
const fs::path kShipped = fs::path(JOINTNET_SOURCE_DIR) / "deploy/placements/netns.yaml";

/// The shipped netns placement under another name (so that tests never share namespaces).
fs::path placement_named(const std::string& name, const std::string& extra_edit = {}) {
  std::ifstream in(kShipped);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text = std::regex_replace(text, std::regex("\nname: jn4\n"), "\nname: " + name + "\n");
  if (!extra_edit.empty()) text += extra_edit;
  const fs::path p = fs::temp_directory_path() /
                     ("jointnet_placement_" + name + "_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(p) << text;
  return p;
}

/// The namespaces named jn-<name>-* that exist.
std::vector<std::string> namespaces_of(const std::string& name) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/run/netns", ec))
    if (e.path().filename().string().rfind("jn-" + name + "-", 0) == 0)
      out.push_back(e.path().filename().string());
  return out;
}

bool discovery_server_runs_for(const std::string& name) {
  return cli_test::run_command("ip netns pids jn-" + name + "-ds")
             .output.find_first_of("0123456789") != std::string::npos;
}

cli_test::CommandResult jointnet(const std::string& args) {
  return cli_test::run_command(kJointnet + " " + args);
}

class DeployNetns : public ::testing::Test {
 protected:
  void SetUp() override {
    if (::geteuid() != 0) GTEST_SKIP() << "network namespaces need root (run the tests as root)";
    const auto probe =
        cli_test::run_command("ip netns add jn-probe-" + std::to_string(::getpid()) +
                              " && ip netns del jn-probe-" + std::to_string(::getpid()));
    if (probe.exit_code != 0)
      GTEST_SKIP() << "cannot create a network namespace here: " << probe.output;
  }
};

std::unique_ptr<jointnet::deploy::ChildProcess> start_jointnet(const std::vector<std::string>& args,
                                                               const std::string& tag) {
  std::vector<std::string> argv{kJointnet};
  argv.insert(argv.end(), args.begin(), args.end());
  return std::make_unique<jointnet::deploy::ChildProcess>(
      "jointnet", argv,
      fs::temp_directory_path() /
          ("jointnet_deploy_" + tag + "_" + std::to_string(::getpid()) + ".log"));
}

/// The packets the hub's end of `part`'s veth pair sent (into that namespace).
long long tx_packets(const std::string& name, const std::string& part) {
  const auto r = cli_test::run_command("ip -n jn-" + name + "-hub -s -o link show v-" + part);
  std::smatch m;
  // "... TX: bytes packets errors ...\    <bytes> <packets> ..."
  if (!std::regex_search(r.output, m, std::regex(R"(TX:[^\\]*\\\s+([0-9]+)\s+([0-9]+))")))
    return -1;
  return std::stoll(m[2]);
}

TEST_F(DeployNetns, LockstepAcrossNamespacesEqualsTheInProcessLoop) {
  const std::string name = "jnta";
  const fs::path file = placement_named(name);
  const fs::path out = cli_test::fresh_dir("jointnet_deploy", "lockstep");
  const auto up = jointnet("deploy up " + file.string());
  ASSERT_EQ(up.exit_code, 0) << up.output;
  EXPECT_EQ(namespaces_of(name).size(), 9u) << up.output;  // hub, ds, run, plant, designer, 4
  EXPECT_TRUE(discovery_server_runs_for(name));

  const auto run = jointnet("run --deploy " + file.string() +
                            " --mode lockstep --experiment step --duration 3 --domain 40"
                            " --no-plots --quiet --out " +
                            out.string());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  // The samples crossed the bridge: the plant's namespace received thousands of packets.
  EXPECT_GT(tx_packets(name, "plant"), 3000) << "no RTPS traffic through the plant's veth";
  EXPECT_GT(tx_packets(name, "agent3"), 3000);
  EXPECT_EQ(namespaces_of(name).size(), 9u) << "a run on an up deployment leaves it up";

  const auto down = jointnet("deploy down " + file.string());
  EXPECT_EQ(down.exit_code, 0) << down.output;
  EXPECT_THAT(namespaces_of(name), ::testing::IsEmpty());
  EXPECT_EQ(cli_test::count_nodes(40), 0);
  ASSERT_EQ(run.exit_code, 0);

  using namespace jointnet;
  const auto robot = plant::RobotModel::load(runtime_test::kArm);
  const int n = robot.num_joints();
  const deploy::Experiment e = deploy::make_experiment("step", n, robot.sample_period_s(), 3.0);
  ASSERT_EQ(e.phases.size(), 1u);
  deploy::ClosedLoopOptions o;
  o.ticks = e.phases[0].ticks(robot.sample_period_s());
  const deploy::Trace ref = deploy::run_closed_loop_in_process(
      robot, runtime_test::arm_design().gains, e.phases[0].references, o);
  const deploy::Trace got =
      deploy::read_trace_csv(out / "phases" / ("1_" + e.phases[0].name + ".trace.csv"));
  ASSERT_EQ(got.rows, ref.rows);
  double worst = 0.0;
  for (std::size_t k = 0; k < ref.rows; ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    for (Eigen::Index j = 0; j < 4 * n; ++j) {
      worst = std::max({worst, std::abs(got.x_true(r, j) - ref.x_true(r, j)),
                        std::abs(got.x_measured(r, j) - ref.x_measured(r, j))});
      ASSERT_LE(std::abs(got.x_true(r, j) - ref.x_true(r, j)), 1e-12) << "x" << j << " tick " << k;
      ASSERT_LE(std::abs(got.x_measured(r, j) - ref.x_measured(r, j)), 1e-12)
          << "measured x" << j << " tick " << k;
    }
    for (int i = 0; i < n; ++i) {
      worst = std::max(worst, std::abs(got.u(r, i) - ref.u(r, i)));
      ASSERT_LE(std::abs(got.u(r, i) - ref.u(r, i)), 1e-12) << "u" << i + 1 << " tick " << k;
    }
  }
  std::printf("[ netns lockstep vs in-process ] %zu ticks: max difference %.3g\n", ref.rows, worst);
  fs::remove_all(out);
  fs::remove(file);
}

// Ctrl-C mid-run: the run stops every node and removes the deployment it brought up.
TEST_F(DeployNetns, CtrlCMidRunLeavesNothing) {
  const std::string name = "jntc";
  const fs::path file = placement_named(name);
  const fs::path out = cli_test::fresh_dir("jointnet_deploy", "sigint");
  const auto launcher = start_jointnet(
      {"run", "--deploy", file.string(), "--mode", "realtime", "--experiment", "step", "--duration",
       "30", "--domain", "42", "--no-plots", "--out", out.string()},
      "sigint");
  ASSERT_TRUE(cli_test::wait_until(
      [&] { return launcher->poll() || launcher->log().find("running") != std::string::npos; }, 90s,
      50ms))
      << launcher->log_tail();
  ASSERT_FALSE(launcher->poll()) << launcher->log_tail();
  EXPECT_EQ(cli_test::count_nodes(42), 6);
  ::kill(launcher->pid(), SIGINT);
  const auto rc = launcher->wait_for(30s);
  ASSERT_TRUE(rc.has_value()) << "the launcher did not stop on SIGINT";
  EXPECT_EQ(*rc, cli_test::code(jointnet::ExitCode::kInterrupted)) << launcher->log_tail();
  EXPECT_THAT(namespaces_of(name), ::testing::IsEmpty());
  EXPECT_EQ(cli_test::count_nodes(42), 0);
  EXPECT_FALSE(discovery_server_runs_for(name));
  jointnet("deploy down " + file.string());  // in case the checks above failed
  fs::remove(launcher->log_path());
  fs::remove_all(out);
  fs::remove(file);
}

// A launcher killed without a chance to clean up (SIGKILL): its nodes die with it, and
// `deploy down` removes the namespaces and stops the Discovery Server it left.
TEST_F(DeployNetns, DownCleansUpAfterAKilledLauncher) {
  const cli_test::DomainCleanup cleanup{41};  // the killed launcher's claim of domain 41
  const std::string name = "jntk";
  const fs::path file = placement_named(name);
  const fs::path out = cli_test::fresh_dir("jointnet_deploy", "sigkill");
  const auto launcher = start_jointnet(
      {"run", "--deploy", file.string(), "--mode", "lockstep", "--experiment", "step", "--duration",
       "30", "--domain", "41", "--no-plots", "--out", out.string()},
      "sigkill");
  ASSERT_TRUE(cli_test::wait_until(
      [&] { return launcher->poll() || launcher->log().find("running") != std::string::npos; }, 90s,
      50ms))
      << launcher->log_tail();
  ASSERT_FALSE(launcher->poll()) << launcher->log_tail();
  ::kill(launcher->pid(), SIGKILL);
  ASSERT_TRUE(launcher->wait_for(10s).has_value());
  EXPECT_TRUE(cli_test::wait_until([] { return cli_test::count_nodes(41) == 0; }, 10s, 100ms));
  EXPECT_EQ(namespaces_of(name).size(), 9u) << "left behind by the killed launcher";
  const auto down = jointnet("deploy down " + file.string());
  EXPECT_EQ(down.exit_code, 0) << down.output;
  EXPECT_THAT(down.output, HasSubstr("removed 9 namespaces"));
  EXPECT_THAT(namespaces_of(name), ::testing::IsEmpty());
  EXPECT_FALSE(discovery_server_runs_for(name));
  const auto again = jointnet("deploy down " + file.string());  // idempotent
  EXPECT_EQ(again.exit_code, 0) << again.output;
  EXPECT_THAT(again.output, HasSubstr("removed 0 namespaces"));
  fs::remove(launcher->log_path());
  fs::remove_all(out);
  fs::remove(file);
}

/// The longest run of consecutive ticks in which joint `j` (0-based)'s command never reached the
/// plant, over rows [from, to).
std::size_t longest_gap(const jointnet::deploy::Trace& t, int j, std::size_t from, std::size_t to) {
  std::size_t best = 0, run = 0;
  for (std::size_t k = from; k < to; ++k) {
    run = t.plant_receive_ns(static_cast<Eigen::Index>(k), j) == 0 ? run + 1 : 0;
    best = std::max(best, run);
  }
  return best;
}

/// The share of rows [from, to) in which joint `j`'s command reached the plant.
double received_share(const jointnet::deploy::Trace& t, int j, std::size_t from, std::size_t to) {
  std::size_t got = 0;
  for (std::size_t k = from; k < to; ++k)
    if (t.plant_receive_ns(static_cast<Eigen::Index>(k), j) != 0) ++got;
  return static_cast<double>(got) / static_cast<double>(to - from);
}

// Faults on the network, mid-run (realtime): the Discovery Server killed 1 s into the loop
// changes nothing for the matched nodes (the loop runs 11 s more, longer than the 10 s lease),
// and agent 2's link set down for 200 ms shows as a gap of missing commands on joint 2 only
// while it is down, after which joint 2 recovers.
TEST_F(DeployNetns, ALinkDownAndAKilledDiscoveryServerMidRun) {
  const std::string name = "jntf";
  const fs::path file = placement_named(name);
  const fs::path out = cli_test::fresh_dir("jointnet_deploy", "faults");
  const auto up = jointnet("deploy up " + file.string());
  ASSERT_EQ(up.exit_code, 0) << up.output;
  const auto launcher = start_jointnet(
      {"run", "--deploy", file.string(), "--mode", "realtime", "--experiment", "step", "--duration",
       "12", "--domain", "47", "--no-plots", "--out", out.string()},
      "faults");
  const bool running = cli_test::wait_until(
      [&] { return launcher->poll() || launcher->log().find("running") != std::string::npos; }, 90s,
      20ms);
  std::this_thread::sleep_for(1s);
  const auto kill_ds = cli_test::run_command("kill -9 $(ip netns pids jn-" + name + "-ds)");
  std::this_thread::sleep_for(2s);
  const std::string link = "ip -n jn-" + name + "-agent2 link set eth0 ";
  const auto down_rc = cli_test::run_command(link + "down");
  std::this_thread::sleep_for(200ms);
  const auto up_rc = cli_test::run_command(link + "up");
  const auto rc = launcher->wait_for(120s);
  const auto down = jointnet("deploy down " + file.string());
  EXPECT_EQ(down.exit_code, 0) << down.output;
  EXPECT_THAT(namespaces_of(name), ::testing::IsEmpty());
  ASSERT_TRUE(running) << launcher->log_tail();
  EXPECT_EQ(kill_ds.exit_code, 0) << kill_ds.output;
  EXPECT_EQ(down_rc.exit_code, 0) << down_rc.output;
  EXPECT_EQ(up_rc.exit_code, 0) << up_rc.output;
  ASSERT_TRUE(rc.has_value()) << "the run did not end";
  // 0, or 1 (a check failed: this machine's load can make a realtime step miss its settling).
  EXPECT_TRUE(*rc == 0 || *rc == cli_test::code(jointnet::ExitCode::kChecksFailed))
      << launcher->log_tail();

  const auto t = jointnet::deploy::read_trace_csv(out / "phases" / "1_step.trace.csv");
  ASSERT_EQ(t.rows, 12000u) << "the plant ran every tick";
  ASSERT_TRUE(t.has_latency());
  EXPECT_GE(longest_gap(t, 1, 0, t.rows), 150u) << "joint 2's 200 ms without a link";
  std::printf("[ faults ] longest gap of missing commands (ticks), joints 1-4: %zu %zu %zu %zu\n",
              longest_gap(t, 0, 0, t.rows), longest_gap(t, 1, 0, t.rows),
              longest_gap(t, 2, 0, t.rows), longest_gap(t, 3, 0, t.rows));
  for (int j = 0; j < 4; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    // After both faults (the last 2 s): every joint's commands arrive again.
    EXPECT_GE(received_share(t, j, t.rows - 2000, t.rows), 0.5);
  }
  fs::remove(launcher->log_path());
  fs::remove_all(out);
  fs::remove(file);
}

/// A ping-pong between two new participants, the ping in the plant's namespace and the pong in
/// agent 1's (found through the Discovery Server only): the ping's exit status.
int pingpong_across(const std::string& name, int domain, const std::string& tag) {
  const std::vector<std::string> common{JOINTNET_PINGPONG_EXE,
                                        "--count",
                                        "200",
                                        "--warmup",
                                        "10",
                                        "--timeout-ms",
                                        "4000",
                                        "--domain",
                                        std::to_string(domain),
                                        "--profile",
                                        "deployment_client"};
  const auto in = [&](const std::string& part, const std::string& role) {
    std::vector<std::string> argv{"/usr/sbin/ip", "netns", "exec", "jn-" + name + "-" + part};
    argv.insert(argv.end(), common.begin(), common.end());
    argv.insert(argv.end(), {"--role", role});
    return argv;
  };
  const fs::path logs = fs::temp_directory_path();
  const std::string stem = "jointnet_deploy_" + tag + "_" + std::to_string(::getpid());
  jointnet::deploy::ChildProcess pong("pong", in("agent1", "pong"), logs / (stem + ".pong.log"));
  jointnet::deploy::ChildProcess ping("ping", in("plant", "ping"), logs / (stem + ".ping.log"));
  const auto rc = ping.wait_for(60s);
  pong.stop();
  fs::remove(pong.log_path());
  fs::remove(ping.log_path());
  return rc ? *rc : -1;
}

// Without its Discovery Server a deployment's new participants do not find each other; after
// `deploy restart-discovery` they do.
TEST_F(DeployNetns, NewNodesAreDiscoveredAfterTheDiscoveryServerRestarts) {
  const std::string name = "jntr";
  const fs::path file = placement_named(name);
  const auto up = jointnet("deploy up " + file.string());
  ASSERT_EQ(up.exit_code, 0) << up.output;
  EXPECT_EQ(pingpong_across(name, 48, "ds_up"), 0) << "with the server";
  const auto kill_ds = cli_test::run_command("kill -9 $(ip netns pids jn-" + name + "-ds)");
  EXPECT_EQ(kill_ds.exit_code, 0) << kill_ds.output;
  EXPECT_TRUE(cli_test::wait_until([&] { return !discovery_server_runs_for(name); }, 5s));
  EXPECT_NE(pingpong_across(name, 48, "ds_dead"), 0) << "no server: no discovery";
  const auto restart = jointnet("deploy restart-discovery " + file.string());
  EXPECT_EQ(restart.exit_code, 0) << restart.output;
  EXPECT_EQ(pingpong_across(name, 48, "ds_restarted"), 0) << "after the restart";
  const auto down = jointnet("deploy down " + file.string());
  EXPECT_EQ(down.exit_code, 0) << down.output;
  EXPECT_THAT(namespaces_of(name), ::testing::IsEmpty());
  fs::remove(file);
}

/// A live swap from a new participant in the launcher's namespace (`jointnet swap` to the
/// running designer, the run's own gains again): it needs the running designer, and through it
/// every running agent, to be known to the Discovery Server. The swap's exit status.
int swap_from_run_namespace(const std::string& name, int domain, const fs::path& gains,
                            int discovery_timeout_ms = 2000) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto r =
      cli_test::run_command("ip netns exec jn-" + name + "-run " + kJointnet + " swap --gains " +
                            gains.string() + " --domain " + std::to_string(domain) +
                            " --profile deployment_client --discovery-timeout-ms " +
                            std::to_string(discovery_timeout_ms) + " --timeout-ms 4000 --quiet");
  std::printf("[ ds restart ] swap: exit %d after %.2f s\n", r.exit_code,
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return r.exit_code;
}

// `deploy restart-discovery` mid-run (realtime): the loop keeps its links (the matched nodes
// talk to each other, not through the server), and the running nodes re-register with the new
// server: a participant started right after the restart finds the running designer and its
// agents (a live swap commits, at the first attempt: restart-discovery starts the new server only
// once the clients have dropped the old one, whose GUID prefix it shares). The time from the
// restart command to that committed swap is the gap.
TEST_F(DeployNetns, RunningNodesRediscoverThroughARestartedDiscoveryServer) {
  const std::string name = "jntq";
  const int domain = 49;
  const fs::path file = placement_named(name);
  const fs::path out = cli_test::fresh_dir("jointnet_deploy", "ds_restart");
  const auto up = jointnet("deploy up " + file.string());
  ASSERT_EQ(up.exit_code, 0) << up.output;
  const auto launcher = start_jointnet(
      {"run", "--deploy", file.string(), "--mode", "realtime", "--experiment", "step", "--duration",
       "20", "--domain", std::to_string(domain), "--no-plots", "--out", out.string()},
      "ds_restart");
  const bool running = cli_test::wait_until(
      [&] { return launcher->poll() || launcher->log().find("running") != std::string::npos; }, 90s,
      20ms);
  // The probe with the first server (its own cost: a new participant, discovery, a swap).
  const auto t_before = std::chrono::steady_clock::now();
  const int before = swap_from_run_namespace(name, domain, out / "gains.yaml");
  const double probe_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_before).count();
  const auto t_restart = std::chrono::steady_clock::now();
  const auto restart = jointnet("deploy restart-discovery " + file.string());
  const double restart_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_restart).count();
  int after = -1, attempts = 0;
  while (after != 0 && std::chrono::steady_clock::now() - t_restart < 25s && !launcher->poll()) {
    after = swap_from_run_namespace(name, domain, out / "gains.yaml", 10000);
    ++attempts;
  }
  const double gap_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_restart).count();
  const auto rc = launcher->wait_for(120s);
  const auto down = jointnet("deploy down " + file.string());
  EXPECT_EQ(down.exit_code, 0) << down.output;
  EXPECT_THAT(namespaces_of(name), ::testing::IsEmpty());
  ASSERT_TRUE(running) << launcher->log_tail();
  EXPECT_EQ(before, 0) << "the swap with the first server";
  EXPECT_EQ(restart.exit_code, 0) << restart.output;
  EXPECT_EQ(after, 0) << "no swap committed within 25 s of the restart (" << attempts
                      << " attempts)";
  EXPECT_EQ(attempts, 1) << "the first participant started after the restart found the designer";
  std::printf(
      "[ ds restart ] probe with the first server %.2f s; restart-discovery took %.2f s; "
      "committed %.2f s after the restart command, attempt %d\n",
      probe_s, restart_s, gap_s, attempts);
  ASSERT_TRUE(rc.has_value()) << "the run did not end";
  // 0, or 6 (a check failed: this machine's load can make a realtime step miss its settling).
  EXPECT_TRUE(*rc == 0 || *rc == cli_test::code(jointnet::ExitCode::kChecksFailed))
      << launcher->log_tail();
  const auto t = jointnet::deploy::read_trace_csv(out / "phases" / "1_step.trace.csv");
  ASSERT_EQ(t.rows, 20000u) << "the plant ran every tick";
  ASSERT_TRUE(t.has_latency());
  std::printf(
      "[ ds restart ] longest gap of missing commands (ticks), joints 1-4: %zu %zu %zu "
      "%zu\n",
      longest_gap(t, 0, 0, t.rows), longest_gap(t, 1, 0, t.rows), longest_gap(t, 2, 0, t.rows),
      longest_gap(t, 3, 0, t.rows));
  for (int j = 0; j < 4; ++j) {
    SCOPED_TRACE("joint " + std::to_string(j + 1));
    // The links were kept: no joint lost its commands for 0.5 s (a lost link would be seconds:
    // the 10 s lease, then discovery), and the last 2 s every joint's commands arrive.
    EXPECT_LT(longest_gap(t, j, 0, t.rows), 500u);
    EXPECT_GE(received_share(t, j, t.rows - 2000, t.rows), 0.5);
  }
  fs::remove(launcher->log_path());
  fs::remove_all(out);
  fs::remove(file);
}

// Bad placements are refused before anything is created.
TEST_F(DeployNetns, ABadPlacementCreatesNothing) {
  struct Case {
    std::string name, edit, expect;
  };
  const std::vector<Case> cases = {
      {"jntx", "  - {node: gripper, address: 198.18.0.30}\n", "unknown node 'gripper'"},
      {"jnty", "  - {node: agent5, address: 198.18.0.24}\n", "198.18.0.24 is already used"},
      {"jntz", "  - {node: agent5, address: 198.18.1.25}\n", "outside the subnet"},
      {"jntw", "  - {node: agent5, address: 198.18.0.99}\n", "interfaceWhiteList"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path file = placement_named(c.name, c.edit);
    for (const std::string& cmd :
         {"deploy up " + file.string(),
          "run --deploy " + file.string() + " --mode lockstep --domain 43 --no-plots --out " +
              cli_test::fresh_dir("jointnet_deploy", "bad").string()}) {
      const auto r = jointnet(cmd);
      EXPECT_NE(r.exit_code, 0) << cmd;
      EXPECT_THAT(r.output, HasSubstr(file.string())) << cmd;
      EXPECT_THAT(r.output, HasSubstr(c.expect)) << cmd;
      EXPECT_THAT(namespaces_of(c.name), ::testing::IsEmpty()) << cmd;
    }
    fs::remove(file);
  }
  fs::remove_all(cli_test::fresh_dir("jointnet_deploy", "bad"));
}

}  // namespace
