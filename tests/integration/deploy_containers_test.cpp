// `jointnet run --deploy` on the containers back end, end to end: the Pods of deploy/k8s/
// played by `podman kube play` on the deployment's own podman network (198.18.85.0/24), the
// Discovery Server in a container from the jointnet image, every node a container of the image
// in its own Pod (the image's executables, not this build's), real RTPS over UDP. Lockstep equals
// the in-process closed loop; the run (also one interrupted mid-way) leaves no pod, container or
// network; `jointnet deploy down` removes what a SIGKILLed launcher left. DDS domains 85-87. Needs
// root, podman and buildah (skipped with the reason where a container cannot start). The suite
// builds its own image (deploy/containers/build-image.sh, a few seconds) and removes it.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <regex>

#include "cli_test_support.hpp"
#include "domain_cleanup.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/deploy/closed_loop/closed_loop.hpp"
#include "jointnet/deploy/experiments/experiment.hpp"
#include "jointnet/deploy/launcher/process.hpp"
#include "runtime_test_support.hpp"

namespace {

namespace fs = std::filesystem;
namespace cli_test = jointnet::cli_test;
using namespace std::chrono_literals;

const std::string kJointnet = JOINTNET_EXE;
const fs::path kSource = JOINTNET_SOURCE_DIR;
const fs::path kShipped = kSource / "deploy/placements/containers.yaml";
const std::string kPodman =
    "CONTAINERS_CONF=" + (kSource / "deploy/containers/containers.conf").string() + " podman ";
const std::string kImage = "localhost/jointnet-test:" + std::to_string(::getpid());

/// The shipped placement under another name, with the suite's image and the manifest's
/// absolute path.
fs::path placement_named(const std::string& name) {
  std::ifstream in(kShipped);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text = std::regex_replace(text, std::regex("\nname: jnc\n"), "\nname: " + name + "\n");
  text = std::regex_replace(text, std::regex("\nimage: [^\n]*\n"), "\nimage: " + kImage + "\n");
  text =
      std::regex_replace(text, std::regex("\nmanifest: [^\n]*\n"),
                         "\nmanifest: " + (kSource / "deploy/k8s/jointnet.yaml").string() + "\n");
  const fs::path p = fs::temp_directory_path() /
                     ("jointnet_placement_" + name + "_" + std::to_string(::getpid()) + ".yaml");
  std::ofstream(p) << text;
  return p;
}

std::string podman(const std::string& args) { return cli_test::run_command(kPodman + args).output; }

/// Pods, containers and networks of deployment `name` that exist (one per line).
std::string left_of(const std::string& name) {
  return podman("pod ps --filter label=jointnet.deployment=" + name + " --format '{{.Name}}'") +
         podman("ps -a --filter name=^" + name + "- --format '{{.Names}}'") +
         podman("network ls --filter name=^jn-" + name + "$ --format '{{.Name}}'");
}

/// The node processes on `domain` that run the image's executables (/opt/jointnet/bin/...).
int image_nodes(int domain) {
  const auto r = cli_test::run_command(
      "pgrep -c -f '^/opt/jointnet/bin/jointnet-(agent|plant|designer) .*--domain " +
      std::to_string(domain) + "( |$)'");
  return r.output.empty() ? 0 : std::atoi(r.output.c_str());
}

/// The node processes on `domain` that run this build's executables.
int build_nodes(int domain) {
  const std::string build = fs::path(kJointnet).parent_path().parent_path().string();
  const auto r = cli_test::run_command("pgrep -c -f '^" + build +
                                       "/[a-z]+/jointnet-(agent|plant|designer) .*--domain " +
                                       std::to_string(domain) + "( |$)'");
  return r.output.empty() ? 0 : std::atoi(r.output.c_str());
}

void remove_deployment(const std::string& name) {
  podman("pod rm -f -t 0 $(" + kPodman + "pod ps -q --filter label=jointnet.deployment=" + name +
         ")");
  podman("network rm -f jn-" + name);
}

class DeployContainers : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (::geteuid() != 0) {
      skip_ = "podman networks with fixed addresses need root (run the tests as root)";
      return;
    }
    const auto image = cli_test::run_command(
        (kSource / "deploy/containers/build-image.sh").string() + " " +
        fs::path(kJointnet).parent_path().parent_path().string() + " " + kImage);
    if (image.exit_code != 0) {
      skip_ = "cannot build the image here: " + image.output;
      return;
    }
    const auto probe = cli_test::run_command(kPodman + "run --rm --network none --ulimit host " +
                                             kImage + " --help");
    if (probe.exit_code != 0) skip_ = "podman/runc cannot start a container here: " + probe.output;
  }
  static void TearDownTestSuite() { podman("rmi -f " + kImage); }
  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
  }
  static inline std::string skip_;
};

TEST_F(DeployContainers, LockstepAcrossPodsEqualsTheInProcessLoop) {
  const std::string name = "jncta";
  const fs::path file = placement_named(name);
  const fs::path out = cli_test::fresh_dir("jointnet_containers", "lockstep");
  const auto run = cli_test::run_command(kJointnet + " run --deploy " + file.string() +
                                         " --mode lockstep --experiment step --duration 3"
                                         " --domain 85 --no-plots --quiet --out " +
                                         out.string());
  const std::string left = left_of(name);
  remove_deployment(name);
  fs::remove(file);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(left, "") << "left behind by the run";
  EXPECT_EQ(cli_test::count_nodes(85), 0);
  // The played manifest: every Pod of the placement, with its address.
  std::ifstream kube(out / "logs" / (name + ".kube.yaml"));
  const std::string played((std::istreambuf_iterator<char>(kube)),
                           std::istreambuf_iterator<char>());
  for (const char* pod : {"discovery-server", "launcher", "plant", "designer", "agent4"})
    EXPECT_THAT(played, ::testing::HasSubstr("name: " + name + "-" + pod));
  EXPECT_THAT(played, ::testing::HasSubstr("image: " + kImage));
  // The manifest's `node` containers are not played: the launcher ran the nodes from the image.
  EXPECT_THAT(played, ::testing::Not(::testing::HasSubstr("name: node")));
  std::ifstream agent_log(out / "logs" / "1_step.agent2.log");
  const std::string agent((std::istreambuf_iterator<char>(agent_log)),
                          std::istreambuf_iterator<char>());
  EXPECT_THAT(agent, ::testing::HasSubstr("[jointnet-agent 2] started: domain 85"));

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
  for (std::size_t k = 0; k < ref.rows; ++k) {
    const auto r = static_cast<Eigen::Index>(k);
    for (Eigen::Index j = 0; j < 4 * n; ++j) {
      ASSERT_LE(std::abs(got.x_true(r, j) - ref.x_true(r, j)), 1e-12) << "x" << j << " tick " << k;
      ASSERT_LE(std::abs(got.x_measured(r, j) - ref.x_measured(r, j)), 1e-12)
          << "measured x" << j << " tick " << k;
    }
    for (int i = 0; i < n; ++i)
      ASSERT_LE(std::abs(got.u(r, i) - ref.u(r, i)), 1e-12) << "u" << i + 1 << " tick " << k;
  }
  fs::remove_all(out);
}

TEST_F(DeployContainers, InterruptedMidRunLeavesNoPodContainerOrNetwork) {
  const std::string name = "jnctb";
  const fs::path file = placement_named(name);
  const fs::path out = cli_test::fresh_dir("jointnet_containers", "sigint");
  jointnet::deploy::ChildProcess launcher(
      "jointnet",
      {kJointnet, "run", "--deploy", file.string(), "--mode", "realtime", "--experiment", "step",
       "--duration", "30", "--domain", "86", "--no-plots", "--out", out.string()},
      fs::temp_directory_path() / ("jointnet_containers_" + std::to_string(::getpid()) + ".log"));
  const bool running = cli_test::wait_until(
      [&] { return launcher.poll() || launcher.log().find("running") != std::string::npos; }, 90s,
      50ms);
  const std::string up = left_of(name);
  const int from_image = image_nodes(86), from_build = build_nodes(86);
  ::kill(launcher.pid(), SIGINT);
  const auto rc = launcher.wait_for(30s);
  const std::string left = left_of(name);
  remove_deployment(name);
  fs::remove(file);
  ASSERT_TRUE(running) << launcher.log_tail();
  EXPECT_THAT(up, ::testing::HasSubstr(name + "-discovery-server-server")) << "not up mid-run";
  EXPECT_THAT(up, ::testing::HasSubstr("jn-" + name));
  EXPECT_EQ(from_image, 6) << "the nodes run the image's executables";
  EXPECT_EQ(from_build, 0) << "no node runs this build's executables";
  EXPECT_THAT(up, ::testing::HasSubstr(name + "-agent4-jointnet-agent")) << "agent 4's container";
  ASSERT_TRUE(rc.has_value()) << "the launcher did not stop on SIGINT";
  EXPECT_EQ(*rc, cli_test::code(jointnet::ExitCode::kInterrupted)) << launcher.log_tail();
  EXPECT_EQ(left, "") << "left behind by the interrupted run";
  EXPECT_EQ(cli_test::count_nodes(86), 0);
  fs::remove(launcher.log_path());
  fs::remove_all(out);
}

// A launcher killed without a chance to clean up (SIGKILL) leaves its Pods and network (and
// perhaps nodes); `jointnet deploy down` removes them all.
TEST_F(DeployContainers, DeployDownRemovesWhatAKilledLauncherLeft) {
  const cli_test::DomainCleanup cleanup{87};  // the killed launcher's claim of domain 87
  const std::string name = "jnctc";
  const fs::path file = placement_named(name);
  const fs::path out = cli_test::fresh_dir("jointnet_containers", "sigkill");
  jointnet::deploy::ChildProcess launcher(
      "jointnet",
      {kJointnet, "run", "--deploy", file.string(), "--mode", "realtime", "--experiment", "step",
       "--duration", "30", "--domain", "87", "--no-plots", "--out", out.string()},
      fs::temp_directory_path() / ("jointnet_containers_k" + std::to_string(::getpid()) + ".log"));
  const bool running = cli_test::wait_until(
      [&] { return launcher.poll() || launcher.log().find("running") != std::string::npos; }, 90s,
      50ms);
  ::kill(launcher.pid(), SIGKILL);
  const bool stopped = launcher.wait_for(10s).has_value();
  const std::string after_kill = left_of(name);
  const auto down = cli_test::run_command(kJointnet + " deploy down " + file.string());
  const auto status = cli_test::run_command(kJointnet + " deploy status " + file.string());
  const std::string left = left_of(name);
  const int nodes = cli_test::count_nodes(87);
  remove_deployment(name);
  fs::remove(file);
  ASSERT_TRUE(running) << launcher.log_tail();
  EXPECT_TRUE(stopped);
  EXPECT_THAT(after_kill, ::testing::HasSubstr("jn-" + name)) << "the killed launcher cleaned up?";
  EXPECT_EQ(down.exit_code, 0) << down.output;
  EXPECT_THAT(down.output, ::testing::HasSubstr(name + "-plant"));
  EXPECT_EQ(status.exit_code, 1) << status.output;
  EXPECT_EQ(left, "") << "left behind by deploy down";
  EXPECT_EQ(nodes, 0);
  fs::remove(launcher.log_path());
  fs::remove_all(out);
}

}  // namespace
