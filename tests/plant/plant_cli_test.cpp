// `jointnet model` and `jointnet simulate` end to end: run the real binary.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <array>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "jointnet/plant/linearization.hpp"
#include "plant_test_support.hpp"

namespace jointnet::plant {
namespace {

using ::testing::HasSubstr;

struct Result {
  int exit_code;
  std::string output;  // stdout and stderr
};

Result run(const std::string& args, const std::string& binary = "deploy/jointnet") {
  const std::string cmd = std::string(JOINTNET_BINARY_DIR) + "/" + binary + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::string read_file(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ModelCommand, PrintsHomeValuesAndExportsTheLinearModel) {
  const auto out = testing::scratch_dir() / "lin.json";
  const auto r = run("model --robot " + testing::reference_yaml().string() + " --export-linear " +
                     out.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("M(home)"));
  EXPECT_THAT(r.output, HasSubstr("1.3096"));
  EXPECT_THAT(r.output, HasSubstr("7.5411"));  // G1
  EXPECT_THAT(r.output, HasSubstr("natural frequencies"));
  const auto j = nlohmann::json::parse(read_file(out));
  EXPECT_EQ(j["state_order"], "original");
  EXPECT_DOUBLE_EQ(j["T"].get<double>(), 0.001);
  ASSERT_EQ(j["F"].size(), 16u);
  ASSERT_EQ(j["F"][0].size(), 16u);
  ASSERT_EQ(j["H"].size(), 16u);
  ASSERT_EQ(j["H"][0].size(), 4u);
  const auto lin = linearize_at_home(RobotModel::load(testing::reference_yaml()));
  for (int r2 = 0; r2 < 16; ++r2) {
    for (int c = 0; c < 16; ++c)
      EXPECT_DOUBLE_EQ(j["F"][r2][c].get<double>(), lin.discrete.F(r2, c));
    for (int c = 0; c < 4; ++c)
      EXPECT_DOUBLE_EQ(j["H"][r2][c].get<double>(), lin.discrete.H(r2, c));
  }
}

TEST(SimulateCommand, RunsFromACsvAndWritesTrueAndMeasuredStates) {
  const auto dir = testing::scratch_dir();
  {
    std::ofstream u(dir / "u.csv");
    u << "t,u1,u2,u3,u4\n";
    for (int k = 0; k < 300; ++k) u << k * 1e-3 << ",0.907,0.004,0,0.642\n";
  }
  const auto r = run("simulate --robot " + testing::reference_yaml().string() + " --input " +
                     (dir / "u.csv").string() + " --out " + (dir / "x.csv").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream x(dir / "x.csv");
  std::string header, line;
  std::getline(x, header);
  EXPECT_EQ(header.rfind("t,q1,q2,q3,q4,qd1,", 0), 0u);
  EXPECT_THAT(header, HasSubstr(",thd4,m_q1,"));
  int rows = 0;
  while (std::getline(x, line)) ++rows;
  EXPECT_EQ(rows, 301);  // one per sample, plus the final state
  EXPECT_FALSE(std::filesystem::exists(dir / "x.csv.partial"));
}

TEST(SimulateCommand, RejectsABadCsvWithItsLineNumberAndWritesNothing) {
  const auto dir = testing::scratch_dir();
  std::ofstream(dir / "u.csv") << "t,u1,u2,u3,u4\n0,1,1,1,1\n0.001,1,1,1\n";
  const auto r = run("simulate --robot " + testing::reference_yaml().string() + " --input " +
                     (dir / "u.csv").string() + " --out " + (dir / "x.csv").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("u.csv:3: has 4 columns, expected 5"));
  EXPECT_FALSE(std::filesystem::exists(dir / "x.csv"));
}

/// The last state row (t, q1..q4, ...) of a `jointnet simulate` output CSV as numbers.
std::vector<double> last_row(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line, last;
  while (std::getline(in, line)) last = line;
  std::vector<double> v;
  std::stringstream ss(last);
  for (std::string cell; std::getline(ss, cell, ',');) v.push_back(std::stod(cell));
  return v;
}

TEST(SimulateCommand, IntegratorOptionSelectsArkodeAndBothAgree) {
  const auto dir = testing::scratch_dir();
  const std::string common = "simulate --robot " + testing::reference_yaml().string() +
                             " --signal chirp --duration 0.5 --ideal-sensors";
  const auto cv = run(common + " --out " + (dir / "cvode.csv").string());
  ASSERT_EQ(cv.exit_code, 0) << cv.output;
  EXPECT_THAT(cv.output, HasSubstr("cvode steps"));
  const auto erk = run(common + " --integrator arkode-erk --out " + (dir / "erk.csv").string());
  ASSERT_EQ(erk.exit_code, 0) << erk.output;
  EXPECT_THAT(erk.output, HasSubstr("arkode-erk steps 500, rhs evals 2000"));  // RK4, 1 step/sample
  const auto a = last_row(dir / "cvode.csv"), b = last_row(dir / "erk.csv");
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 1; i <= 4; ++i) EXPECT_NEAR(a[i], b[i], 1e-7) << "q" << i;  // same arm
  const auto bad = run(common + " --integrator rk4 --out " + (dir / "x.csv").string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.output, HasSubstr("--integrator 'rk4' must be cvode or arkode-erk"));
}

TEST(PlantNode, OffersTheIntegratorOptionAndRejectsAnUnknownOneBeforeAnyDds) {
  const auto help = run("--help", "plant/jointnet-plant");
  ASSERT_EQ(help.exit_code, 0) << help.output;
  EXPECT_THAT(help.output, HasSubstr("--integrator"));
  EXPECT_THAT(help.output, HasSubstr("arkode-erk"));
  const auto bad = run("--integrator rk4", "plant/jointnet-plant");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.output, HasSubstr("rk4"));
}

// --phase-durations (issue 14, one plant process for every phase of a lockstep run) is checked
// before any DDS entity exists, naming the option and the value.
TEST(PlantNode, BadPhaseDurationsAreRefusedBeforeAnyDds) {
  const auto realtime = run("--mode realtime --phase-durations 1,2", "plant/jointnet-plant");
  EXPECT_EQ(realtime.exit_code, 1) << realtime.output;
  EXPECT_THAT(realtime.output, HasSubstr("--phase-durations: only in lockstep"));
  const auto negative = run("--mode lockstep --phase-durations 1,-2", "plant/jointnet-plant");
  EXPECT_EQ(negative.exit_code, 1) << negative.output;
  EXPECT_THAT(negative.output, HasSubstr("phase 2 has -2 s"));
  const auto trace =
      run("--mode lockstep --phase-durations 1,2 --trace /tmp/never.csv", "plant/jointnet-plant");
  EXPECT_EQ(trace.exit_code, 1) << trace.output;
  EXPECT_THAT(trace.output, HasSubstr("must contain {phase}"));
}

TEST(SimulateCommand, RejectsABadRobot) {
  const auto r = run("simulate --robot /nonexistent.yaml --signal hold --out /tmp/never.csv");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("/nonexistent.yaml"));
}

}  // namespace
}  // namespace jointnet::plant
