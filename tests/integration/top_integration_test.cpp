// `jointnet top` on a running system: the dashboard in a pseudo-terminal (tmux: start it, capture
// the pane) and `--once --json`, each checked against the run's own trace. Own DDS domain 74.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_support.hpp"
#include "domain_cleanup.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/deploy/launcher/process.hpp"

namespace {

namespace fs = std::filesystem;
namespace cli_test = jointnet::cli_test;
using ::testing::HasSubstr;
using namespace std::chrono_literals;

const std::string kJointnet = std::string(JOINTNET_BINARY_DIR) + "/deploy/jointnet";
const std::vector<std::string> kNames = {"j1", "j2", "j3", "j4"};  // models/compact_arm.urdf

struct Range {
  double lo = 1e300, hi = -1e300;
  void add(double v) { lo = std::min(lo, v), hi = std::max(hi, v); }
  bool contains(double v, double slack) const { return v >= lo - slack && v <= hi + slack; }
};

TEST(Top, ShowsARunningSystemInATerminalAndAsJsonAsItsTraceHasIt) {
  // Declared first: ends after the run, when the tmux server (and the `top` it ran) is gone.
  const cli_test::DomainCleanup cleanup{74};
  jointnet::dds::clean_shm();
  const fs::path out = cli_test::fresh_dir("jointnet_top", "run");
  fs::create_directories(out);
  jointnet::deploy::ChildProcess run(
      "run",
      {kJointnet, "run", "--mode", "realtime", "--experiment", "step", "--duration", "8",
       "--no-plots", "--domain", "74", "--out", (out / "run").string()},
      out / "run.log");
  ASSERT_TRUE(run.wait_for_log("running", 120s)) << run.log_tail();

  const std::string sock = "jointnet_top_test_" + std::to_string(::getpid());
  const std::string tmux = "tmux -L " + sock + " ";
  auto r = cli_test::run_command(tmux + "new-session -d -x 150 -y 30 '" + kJointnet +
                                 " top --domain 74'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::this_thread::sleep_for(2500ms);
  const auto pane = cli_test::run_command(tmux + "capture-pane -p");
  const auto json_run = cli_test::run_command(kJointnet + " top --once --json --wait 1.5 " +
                                              "--domain 74 2>/dev/null");
  cli_test::run_command(tmux + "kill-server");
  ASSERT_TRUE(run.wait_for(120s).has_value());
  // 0, or 6 when a control check fails on a loaded machine: either way the run ran to its end.
  EXPECT_THAT(*run.poll(), ::testing::AnyOf(0, 6)) << run.log_tail();

  std::vector<fs::path> traces;
  for (const auto& e : fs::directory_iterator(out / "run" / "phases"))
    if (e.path().string().ends_with(".trace.csv")) traces.push_back(e.path());
  ASSERT_EQ(traces.size(), 1u);
  const auto trace = jointnet::deploy::read_trace_csv(traces[0]);
  const int n = trace.num_joints;
  ASSERT_EQ(n, 4);
  std::vector<Range> q(n), th(n), u(n), ref(n);
  for (std::size_t row = 0; row < trace.rows; ++row)
    for (int j = 0; j < n; ++j) {
      const auto R = static_cast<Eigen::Index>(row);
      q[j].add(trace.x_measured(R, j));
      th[j].add(trace.x_measured(R, 2 * n + j));
      if (std::isfinite(trace.u(R, j))) u[j].add(trace.u(R, j));
      if (std::isfinite(trace.reference(R, j))) ref[j].add(trace.reference(R, j));
    }

  // The terminal: header, one row per joint with numbers the run had, the participants.
  const std::string& text = pane.output;
  EXPECT_THAT(text, HasSubstr("DDS domain 74"));
  // The plant publishes no status of its own (jointnet/plant/status has no writer yet): top
  // shows it running from its states.
  EXPECT_THAT(text, HasSubstr("plant: running"));
  EXPECT_THAT(text, HasSubstr("designer: gains v1"));
  EXPECT_THAT(text, HasSubstr("jointnet-plant"));
  EXPECT_THAT(text, HasSubstr("jointnet-agent-4"));
  for (int j = 0; j < n; ++j) {
    const auto at = text.find("\n" + std::to_string(j + 1) + "  " + kNames[j]);
    ASSERT_NE(at, std::string::npos) << text;
    std::istringstream row(text.substr(at + 1, text.find('\n', at + 1) - at - 1));
    int id = 0;
    std::string name;
    double r_rad = 0, q_rad = 0, th_rad = 0, u_v = 0;
    row >> id >> name >> r_rad >> q_rad >> th_rad >> u_v;
    ASSERT_TRUE(row) << text;
    EXPECT_TRUE(q[j].contains(q_rad, 1e-4)) << kNames[j] << " q " << q_rad << "\n" << text;
    EXPECT_TRUE(th[j].contains(th_rad, 1e-4)) << kNames[j] << " th " << th_rad;
    EXPECT_TRUE(u[j].contains(u_v, 1e-3)) << kNames[j] << " u " << u_v;
    EXPECT_TRUE(ref[j].contains(r_rad, 1e-4)) << kNames[j] << " r " << r_rad;
  }

  // The JSON snapshot.
  ASSERT_EQ(json_run.exit_code, 0) << json_run.output;
  const auto js = nlohmann::json::parse(json_run.output);
  EXPECT_EQ(js["domain"], 74);
  EXPECT_EQ(js["plant"]["running"], true);
  EXPECT_EQ(js["designer"]["active_version"], 1);
  const auto parts = js["participants"].get<std::vector<std::string>>();
  for (const std::string want : {"jointnet-plant", "jointnet-designer", "jointnet-run",
                                 "jointnet-agent-1", "jointnet-agent-4"})
    EXPECT_NE(std::find(parts.begin(), parts.end(), want), parts.end()) << want;
  ASSERT_EQ(js["joints"].size(), 4u);
  for (int j = 0; j < n; ++j) {
    const auto& jj = js["joints"][j];
    EXPECT_EQ(jj["name"], kNames[j]);
    EXPECT_EQ(jj["gains_version"], 1);
    EXPECT_THAT(std::string(jj["health"]), ::testing::AnyOf("ok", "saturated"));
    EXPECT_GT(jj["states_received"].get<long>(), 0);
    EXPECT_TRUE(q[j].contains(jj["q_rad"].get<double>(), 0.0)) << jj.dump();
    EXPECT_TRUE(th[j].contains(jj["theta_rad"].get<double>(), 0.0)) << jj.dump();
    EXPECT_TRUE(u[j].contains(jj["u_v"].get<double>(), 0.0)) << jj.dump();
    EXPECT_LE(jj["tick"].get<std::uint64_t>(), trace.tick[trace.rows - 1]);
    const auto& lat = jj["latency_us"]["state"];
    EXPECT_GT(lat["count"].get<int>(), 100) << "about 1000 per second at 1 kHz";
    EXPECT_GT(lat["p50_us"].get<double>(), 0.0);
    EXPECT_GE(lat["p99_us"].get<double>(), lat["p50_us"].get<double>());
  }
  jointnet::dds::clean_shm();
}

TEST(Top, BadOptionsAreClearErrors) {
  auto r = cli_test::run_command(kJointnet + " top --refresh 0 --domain 74");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--refresh: 0"));
  r = cli_test::run_command(kJointnet + " top --once --wait -1 --domain 74");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("--wait: -1"));
  r = cli_test::run_command(kJointnet + " top --robot /nonexistent.yaml --once --domain 74");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent.yaml"));
}

}  // namespace
