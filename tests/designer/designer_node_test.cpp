// The designer node's shell (`jointnet-designer`) as a real process on DDS domain 231 (57 for
// design now with the design options): which
// participant profile it takes (jointnet_coordinator when the QoS file has it, else the default;
// --profile without a fallback) and its exit codes (--exit-after-ack-ms with no agent: 7, peers
// not discovered; a bad profile: 1, naming it). The swap protocol itself is unit-tested in
// swap_coordinator_test.cpp and end to end in tests/integration/swap_integration_test.cpp.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "cli_test_support.hpp"
#include "jointnet/error.hpp"

namespace jointnet {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const std::string kArm = std::string(JOINTNET_SOURCE_DIR) + "/models/compact_arm.yaml";
const std::string kQos = std::string(JOINTNET_SOURCE_DIR) + "/deploy/qos/jointnet_qos.xml";

cli_test::CommandResult designer(const std::string& args, int domain = 231) {
  return cli_test::run_command(std::string(JOINTNET_DESIGNER_EXE) + " --robot " + kArm +
                               " --domain " + std::to_string(domain) +
                               " --exit-after-ack-ms 300 --listen-ms 0 " + args);
}

/// The shipped QoS file without its jointnet_coordinator participant profile.
fs::path qos_without_coordinator() {
  std::ifstream in(kQos);
  std::stringstream ss;
  ss << in.rdbuf();
  std::string xml = ss.str();
  const auto from = xml.find("<participant profile_name=\"jointnet_coordinator\">");
  const auto to = xml.find("</participant>", from);
  EXPECT_NE(from, std::string::npos);
  xml.erase(from, to + std::string("</participant>").size() - from);
  const fs::path p = cli_test::fresh_dir("designer_node", "qos");
  fs::create_directories(p);
  std::ofstream(p / "no_coordinator.xml") << xml;
  return p / "no_coordinator.xml";
}

TEST(DesignerNode, PrefersTheCoordinatorProfileAndExitsNotDiscoveredWithoutAgents) {
  const auto r = designer("--qos-file " + kQos);
  EXPECT_EQ(r.exit_code, to_int(ExitCode::kNotDiscovered)) << r.output;
  EXPECT_THAT(r.output, HasSubstr("designer on domain 231 (profile jointnet_coordinator), joints "
                                  "1..4"));
  EXPECT_THAT(r.output,
              HasSubstr("after 300 ms no agent status with gains v1 active from joint(s) 1, 2, "
                        "3, 4"));
}

TEST(DesignerNode, FallsBackToTheDefaultProfileWhenTheQosFileHasNoCoordinator) {
  const auto r = designer("--qos-file " + qos_without_coordinator().string());
  EXPECT_EQ(r.exit_code, to_int(ExitCode::kNotDiscovered)) << r.output;
  EXPECT_THAT(r.output, HasSubstr("(profile jointnet_default)"));
}

TEST(DesignerNode, AnExplicitProfileIsUsedAsGivenWithoutFallback) {
  auto r = designer("--qos-file " + kQos + " --profile udp_only");
  EXPECT_EQ(r.exit_code, to_int(ExitCode::kNotDiscovered)) << r.output;
  EXPECT_THAT(r.output, HasSubstr("(profile udp_only)"));
  r = designer("--qos-file " + kQos + " --profile no_such_profile");
  EXPECT_EQ(r.exit_code, to_int(ExitCode::kError)) << r.output;
  EXPECT_THAT(r.output, HasSubstr("no participant profile 'no_such_profile'"));
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("designer on domain")));
}

/// h2_cost of a gains file the node wrote.
double h2_cost_of(const fs::path& gains) {
  std::ifstream in(gains);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("h2_cost: ", 0) == 0) return std::stod(line.substr(9));
  ADD_FAILURE() << gains << " has no h2_cost";
  return 0.0;
}

// "Design now" takes the design options of every command that designs (issue 13): with
// --design-method structured-h2 the node publishes the structured-H2 gains, whose true H2 cost is
// far below the paper's LMI's on the same weights (34 272 vs 161 067 on the CompAct arm).
TEST(DesignerNode, DesignNowHonoursTheDesignOptions) {
  const fs::path dir = cli_test::fresh_dir("designer_node", "design_now");
  fs::create_directories(dir);
  auto r = designer("--write-gains " + (dir / "lmi.yaml").string(), 57);
  EXPECT_EQ(r.exit_code, to_int(ExitCode::kNotDiscovered)) << r.output;
  EXPECT_THAT(r.output, HasSubstr("designed decentralized gains (lmi)"));
  r = designer("--design-method structured-h2 --write-gains " + (dir / "h2.yaml").string(), 57);
  EXPECT_EQ(r.exit_code, to_int(ExitCode::kNotDiscovered)) << r.output;
  EXPECT_THAT(r.output, HasSubstr("designed decentralized gains (structured-h2)"));
  const double lmi = h2_cost_of(dir / "lmi.yaml"), h2 = h2_cost_of(dir / "h2.yaml");
  EXPECT_GT(lmi, 0.0);
  EXPECT_LT(h2, 0.5 * lmi);
  // Kd = 0 reaches the published gains.
  r = designer("--design-method structured-h2 --no-link-velocity --write-gains " +
                   (dir / "kd0.yaml").string(),
               57);
  EXPECT_EQ(r.exit_code, to_int(ExitCode::kNotDiscovered)) << r.output;
  std::ifstream kd0(dir / "kd0.yaml");
  std::stringstream k;
  k << kd0.rdbuf();
  EXPECT_THAT(k.str(), HasSubstr("{joint: 1, Kp: "));
  EXPECT_EQ(k.str().find("Kd: 0,"), k.str().find("Kd: "));  // joint 1's Kd is exactly 0
  // Bad values are errors naming the option and the value (as `jointnet run` gives them, exit
  // 1, not a crash); a gains file excludes design options (a usage error).
  r = designer("--design-method bogus", 57);
  EXPECT_EQ(r.exit_code, to_int(ExitCode::kError)) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--design-method: expected lmi or structured-h2, got 'bogus'"));
  r = designer("--design-delay 5", 57);  // structured-h2 only
  EXPECT_EQ(r.exit_code, to_int(ExitCode::kError)) << r.output;
  EXPECT_THAT(r.output, HasSubstr("--design-delay"));
  EXPECT_THAT(r.output, ::testing::Not(HasSubstr("designer on domain")));
  r = designer("--gains " + (dir / "lmi.yaml").string() + " --design-method structured-h2", 57);
  EXPECT_EQ(r.exit_code, to_int(ExitCode::kUsage)) << r.output;
  EXPECT_THAT(r.output, HasSubstr("excludes"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace jointnet
