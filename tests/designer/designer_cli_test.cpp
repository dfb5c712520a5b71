// `jointnet design` end to end: runs the real executable on the shipped arm and checks its JSON,
// the exported model and the gains file against the library.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <future>
#include <nlohmann/json.hpp>
#include <string>

#include <sys/wait.h>

#include "jointnet/designer/analysis.hpp"
#include "jointnet/designer/gains_file.hpp"

namespace fs = std::filesystem;
namespace jd = jointnet::designer;

namespace {

const fs::path kExe = fs::path(JOINTNET_BINARY_DIR) / "deploy" / "jointnet";
const fs::path kArm = fs::path(JOINTNET_SOURCE_DIR) / "models" / "compact_arm.yaml";

int run(const std::string& args, const fs::path& log) {
  const std::string cmd = kExe.string() + " design --robot " + kArm.string() + " " + args + " > " +
                          log.string() + " 2>&1";
  return std::system(cmd.c_str());
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream f(p);
  return nlohmann::json::parse(f);
}

Eigen::MatrixXd matrix(const nlohmann::json& j) {
  Eigen::MatrixXd m(j.size(), j.at(0).size());
  for (std::size_t r = 0; r < j.size(); ++r) {
    for (std::size_t c = 0; c < j[r].size(); ++c)
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = j[r][c].get<double>();
  }
  return m;
}

}  // namespace

TEST(DesignerCli, DecentralizedJsonModelAndGainsFile) {
  ASSERT_TRUE(fs::exists(kExe)) << kExe;
  const fs::path dir = fs::path(JOINTNET_BINARY_DIR) / "designer_cli_test";
  fs::create_directories(dir);
  ASSERT_EQ(run("--json " + (dir / "d.json").string() + " --export-model " +
                    (dir / "m.json").string() + " --gains-out " + (dir / "g.yaml").string(),
                dir / "log.txt"),
            0);
  const auto d = read_json(dir / "d.json");
  EXPECT_EQ(d["structure"], "decentralized");
  EXPECT_EQ(d["decision_variables"], 90);
  ASSERT_EQ(d["gains"].size(), 4u);
  EXPECT_NEAR(d["gains"][0][0].get<double>(), -8.24, 0.03 * 8.24);
  EXPECT_NEAR(d["gains"][1][2].get<double>(), 277.07, 0.03 * 277.07);
  EXPECT_GE(d["h2_cost"].get<double>(), d["lqr_h2_cost"].get<double>());
  EXPECT_LT(d["spectral_radius"].get<double>(), 0.99999);
  EXPECT_EQ(d["solver_status"], "Success: SDP solved");
  for (const char* key : {"lmi_objective", "solve_ms", "iterations", "modes", "bandwidth_hz"}) {
    EXPECT_TRUE(d.contains(key)) << key;
  }
  // The exported model reproduces the reported H2 cost with the reported gains.
  const auto m = read_json(dir / "m.json");
  EXPECT_EQ(m["state_order"], "per_joint");
  jd::AugmentedModel am;
  am.num_joints = 4;
  am.period_s = m["T"].get<double>();
  am.A = matrix(m["A"]);
  am.B = matrix(m["B"]);
  am.Br = matrix(m["Br"]);
  am.Q = matrix(m["Q"]);
  am.R = matrix(m["R"]);
  am.beta = m["beta"].get<double>();
  am.delta = m["delta"].get<double>();
  const auto gains = jd::load_gains_yaml(dir / "g.yaml", 4);
  const Eigen::MatrixXd K = jd::gains_to_matrix(gains);
  EXPECT_NEAR(jd::h2_cost(am, K), d["h2_cost"].get<double>(), 1e-9 * d["h2_cost"].get<double>());
  EXPECT_NEAR(K(0, 0), d["gains"][0][0].get<double>(), 1e-12);
}

TEST(DesignerCli, LqrJsonHasKAndRefusesAGainsFile) {
  const fs::path dir = fs::path(JOINTNET_BINARY_DIR) / "designer_cli_test";
  fs::create_directories(dir);
  ASSERT_EQ(run("--structure lqr --json " + (dir / "lqr.json").string(), dir / "lqr.txt"), 0);
  const auto d = read_json(dir / "lqr.json");
  EXPECT_EQ(d["K"].size(), 4u);
  EXPECT_EQ(d["K"][0].size(), 20u);
  EXPECT_TRUE(d["lmi_objective"].is_null());
  EXPECT_NEAR(d["cost_ratio"].get<double>(), 1.0, 1e-12);
  EXPECT_NE(run("--structure lqr --gains-out " + (dir / "x.yaml").string(), dir / "x.txt"), 0);
  EXPECT_NE(run("--structure nonsense", dir / "y.txt"), 0);
  std::ifstream f(dir / "y.txt");
  const std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("expected decentralized, centralized-lmi or lqr"), std::string::npos) << text;
}

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream f(p);
  return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

/// Runs `jointnet ARGS` (any subcommand), output to `log`; returns the exit status.
int run_any(const std::string& args, const fs::path& log) {
  const std::string cmd = kExe.string() + " " + args + " > " + log.string() + " 2>&1";
  return std::system(cmd.c_str());
}

}  // namespace

// --method structured-h2 --compare: the JSON carries the optimization and the three gains side
// by side; the structured-H2 gain is block diagonal in the gains file and beats the LMI.
TEST(DesignerCli, StructuredH2WithComparison) {
  const fs::path dir = fs::path(JOINTNET_BINARY_DIR) / "designer_cli_test";
  fs::create_directories(dir);
  ASSERT_EQ(run("--method structured-h2 --compare --json " + (dir / "h2.json").string() +
                    " --gains-out " + (dir / "h2.yaml").string(),
                dir / "h2.txt"),
            0)
      << read_text(dir / "h2.txt");
  const auto d = read_json(dir / "h2.json");
  EXPECT_EQ(d["method"], "structured-h2");
  EXPECT_EQ(d["structured_h2"]["start"], "lmi");
  EXPECT_EQ(d["structured_h2"]["stop"], "relative gradient");
  EXPECT_LE(d["cost_ratio"].get<double>(), 1.10);
  const auto& c = d["comparison"];
  ASSERT_TRUE(c.contains("lmi") && c.contains("structured-h2") && c.contains("lqr"));
  EXPECT_NEAR(c["lmi"]["cost_ratio"].get<double>(), 4.96, 0.05);
  EXPECT_NEAR(c["structured-h2"]["h2_cost"].get<double>(), d["h2_cost"].get<double>(),
              1e-9 * d["h2_cost"].get<double>());
  EXPECT_NEAR(c["lqr"]["cost_ratio"].get<double>(), 1.0, 1e-12);
  EXPECT_EQ(c["lmi"]["delay_margin_samples"]["ideal_sensors"], 13);
  EXPECT_EQ(c["lmi"]["delay_margin_samples"]["velocity_estimator"], 8);
  EXPECT_EQ(c["structured-h2"]["bandwidth_hz"].size(), 4u);
  EXPECT_EQ(c["structured-h2"]["slowest_modes"].size(), 3u);
  const jd::GainSet g = jd::load_gains_yaml(dir / "h2.yaml", 4);
  EXPECT_NEAR(g.h2_cost, d["h2_cost"].get<double>(), 1e-6 * g.h2_cost);
  const std::string text = read_text(dir / "h2.txt");
  EXPECT_NE(text.find("side by side"), std::string::npos) << text;
  EXPECT_NE(text.find("stop: relative gradient"), std::string::npos) << text;
}

// Every new option's bad values: a clear error naming the option and the value, exit != 0.
TEST(DesignerCli, BadMethodValuesAreClearErrors) {
  const fs::path dir = fs::path(JOINTNET_BINARY_DIR) / "designer_cli_test";
  fs::create_directories(dir);
  const std::pair<std::string, std::string> cases[] = {
      {"design --method sdp", "--method: expected lmi or structured-h2, got 'sdp'"},
      {"design --method structured-h2 --structure lqr", "--method structured-h2 designs"},
      {"design --compare --structure lqr", "--compare compares decentralized designs"},
      {"run --design-method H2 --out " + (dir / "r").string(),
       "--design-method: expected lmi or structured-h2, got 'H2'"},
      {"bench delay --design-method x --out " + (dir / "b").string(),
       "--design-method: expected lmi or structured-h2, got 'x'"},
      {"swap --method lmix", "--method: expected lmi or structured-h2, got 'lmix'"},
      {"run --design-set integrator_on=motor --out " + (dir / "r").string(),
       "integrator_on: expected motor_position or link_position, got 'motor'"},
      {"run --design-method structured-h2 --gains x.yaml --out " + (dir / "r").string(),
       "--gains excludes --design-method"},
      // The same design options on every command that designs (one helper, the same checks).
      {"design --design-delay 201", "--design-delay: expected 0..200 samples, got 201"},
      {"run --design-delay 300 --out " + (dir / "r").string(),
       "--design-delay: expected 0..200 samples, got 300"},
      {"run --design-delay 5 --out " + (dir / "r").string(),
       "--design-delay / --design-with-estimator need --method structured-h2"},
      {"run --h2-start sometimes --out " + (dir / "r").string(),
       "--h2-start: expected auto, lmi or per-joint-lqr, got 'sometimes'"},
      {"run --design-delay x --out " + (dir / "r").string(), "--design-delay"},
      {"bench delay --no-link-velocity --out " + (dir / "b").string(),
       "--no-link-velocity (Kd = 0) needs --method structured-h2"},
      {"bench delay --design-delay -3 --out " + (dir / "b").string(),
       "--design-delay: expected 0..200 samples, got -3"},
      {"bench delay --gains x.yaml --design-with-estimator --out " + (dir / "b").string(),
       "--gains excludes --design-with-estimator"},
      {"bench latency --design-with-estimator --out " + (dir / "l").string(),
       "--design-delay / --design-with-estimator need --method structured-h2"},
      {"bench latency --design-method sdp --out " + (dir / "l").string(),
       "--design-method: expected lmi or structured-h2, got 'sdp'"},
      {"swap --design-delay 4",
       "--design-delay / --design-with-estimator need --method structured-h2"},
      {"swap --method structured-h2 --gains x.yaml", "--gains excludes --method"},
  };
  int i = 0;
  for (const auto& [args, message] : cases) {
    const fs::path log = dir / ("bad" + std::to_string(i++) + ".txt");
    EXPECT_NE(run_any(args, log), 0) << args;
    const std::string text = read_text(log);
    EXPECT_NE(text.find(message), std::string::npos) << args << "\n" << text;
  }
}

// Link-side accuracy (issue 13, part 3): with the integrator on the link position (--design-set
// integrator_on=link_position) the paper experiment in lockstep (each joint's 10° step in its
// own phase, then the sine) settles every link within 1 mrad of its reference — the paper's
// motor-position integrator leaves about 21 mrad on joints 1-2 — with no more overshoot on any
// joint than the paper's default run beside it (LMI, motor-position integrator). The
// structured-H2 gains reach 1 mrad too (a step of every joint at once, 8 s: with 5 s one joint
// was still 1.6 mrad off). Real processes over DDS, domains 52, 54 and 55.
TEST(DesignerCli, LinkIntegratorReachesOneMilliradianInLockstep) {
  const fs::path dir = fs::path(JOINTNET_BINARY_DIR) / "designer_cli_link";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto run_joints = [&](const std::string& name, int domain, const std::string& args,
                              bool must_pass) {
    const fs::path out = dir / name;
    const int rc = run_any("run --mode lockstep --no-plots --quiet --domain " +
                               std::to_string(domain) + " " + args + " --out " + out.string(),
                           dir / (name + ".txt"));
    if (must_pass) {
      EXPECT_EQ(rc, 0) << read_text(dir / (name + ".txt"));
    }
    if (!fs::exists(out / "summary.json")) {
      ADD_FAILURE() << name << ": no summary.json\n" << read_text(dir / (name + ".txt"));
      return nlohmann::json::array();
    }
    return read_json(out / "summary.json")["joints"];
  };
  const std::string link = " --design-set integrator_on=link_position";
  // The three lockstep runs are independent (own domains, own output folders) and each keeps
  // about one core busy: they run at once, so the test takes about one paper run, not three.
  auto paper_f =
      std::async(std::launch::async, run_joints, "paper_default", 52, "--experiment paper", false);
  auto paper_link_f = std::async(std::launch::async, run_joints, "paper_link", 54,
                                 "--experiment paper" + link, true);
  auto h2_f =
      std::async(std::launch::async, run_joints, "h2_link", 55,
                 "--experiment step --duration 8 --design-method structured-h2" + link, true);
  const auto paper = paper_f.get();
  const auto paper_link = paper_link_f.get();
  const auto h2 = h2_f.get();
  ASSERT_EQ(paper.size(), 4u);
  ASSERT_EQ(paper_link.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& d = paper[i]["step"];
    const auto& l = paper_link[i]["step"];
    SCOPED_TRACE("joint " + std::to_string(i + 1) + ": default " + d.dump() + ", link integrator " +
                 l.dump());
    EXPECT_TRUE(l["settled"].get<bool>());
    EXPECT_LE(std::abs(l["steady_state_error_rad"].get<double>()), 1e-3);
    EXPECT_LE(l["overshoot_pct"].get<double>(), d["overshoot_pct"].get<double>());
  }
  // The paper's default really is off by the spring's gravity deflection on joints 1-2.
  EXPECT_GT(std::abs(paper[0]["step"]["steady_state_error_rad"].get<double>()), 10e-3);
  ASSERT_EQ(h2.size(), 4u);
  for (const auto& j : h2) {
    SCOPED_TRACE("structured-h2 " + j.dump());
    EXPECT_TRUE(j["step"]["settled"].get<bool>());
    EXPECT_LE(std::abs(j["step"]["steady_state_error_rad"].get<double>()), 1e-3);
  }
  fs::remove_all(dir);
}

// Every command that designs takes the design options of `jointnet design` (one CLI helper):
// `jointnet run` with structured-h2, a design delay, the estimator and Kd = 0 runs exactly the
// gains `jointnet design` writes for the same options, and says how they were designed. Real
// processes over DDS (lockstep), domain 53; the run's own checks are not what is tested here.
TEST(DesignerCli, RunDesignsWithTheOptionsOfDesign) {
  const fs::path dir = fs::path(JOINTNET_BINARY_DIR) / "designer_cli_options";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string options = " --design-delay 3 --design-with-estimator --no-link-velocity ";
  ASSERT_EQ(run("--method structured-h2" + options + "--gains-out " + (dir / "g.yaml").string(),
                dir / "design.txt"),
            0)
      << read_text(dir / "design.txt");
  const int rc = run_any(
      "run --mode lockstep --experiment step --duration 3 --no-plots --quiet "
      "--domain 53 --design-method structured-h2" +
          options + "--out " + (dir / "run").string(),
      dir / "run.txt");
  ASSERT_TRUE(WIFEXITED(rc)) << read_text(dir / "run.txt");
  EXPECT_TRUE(WEXITSTATUS(rc) == 0 || WEXITSTATUS(rc) == 6) << read_text(dir / "run.txt");
  const jd::GainSet designed = jd::load_gains_yaml(dir / "g.yaml", 4);
  const jd::GainSet ran = jd::load_gains_yaml(dir / "run" / "gains.yaml", 4);
  for (int i = 0; i < 4; ++i) {
    const auto a = designed.joints[static_cast<std::size_t>(i)].as_array();
    const auto b = ran.joints[static_cast<std::size_t>(i)].as_array();
    for (std::size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]) << "joint " << i + 1;
    EXPECT_EQ(b[1], 0.0) << "Kd of joint " << i + 1;
  }
  const auto s = read_json(dir / "run" / "summary.json");
  EXPECT_EQ(s["gains_source"],
            "designed for this run: structured-h2, 3 samples of command delay, the velocity "
            "estimator, Kd = 0");
  fs::remove_all(dir);
}
