// Robot description loading and validation (issue 2, section 2), and the reference values of
// docs/robot-parameters.md ("Checking a model: what the shipped one gives at home").
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <Eigen/Eigenvalues>

#include "jointnet/plant/dynamics.hpp"
#include "jointnet/plant/errors.hpp"
#include "jointnet/plant/linearization.hpp"
#include "jointnet/plant/simulator.hpp"
#include "jointnet/plant/synthetic_chain.hpp"
#include "plant_test_support.hpp"

namespace jointnet::plant {
namespace {

using ::testing::AllOf;
using testing::edited_robot;
using ::testing::HasSubstr;
using testing::reference_yaml;
using testing::replace_once;

TEST(RobotModel, LoadsTheCompactArm) {
  const auto m = RobotModel::load(reference_yaml());
  ASSERT_EQ(m.num_joints(), 4);
  EXPECT_EQ(m.joint(0).name, "j1");
  EXPECT_DOUBLE_EQ(m.joint(0).spring_stiffness, 188.0);
  EXPECT_DOUBLE_EQ(m.joint(2).spring_stiffness, 103.0);
  EXPECT_DOUBLE_EQ(m.joint(3).spring_damping, 0.30454);
  EXPECT_DOUBLE_EQ(m.joint(1).voltage_gain, 8.311010);
  EXPECT_DOUBLE_EQ(m.joint(3).voltage_limit, 24.0);
  EXPECT_DOUBLE_EQ(m.sample_period_s(), 0.001);
  EXPECT_EQ(m.sensors().link_encoder.bits, 12);
  EXPECT_TRUE(m.sensors().motor_encoder.before_gearbox);
  EXPECT_EQ(m.sensors().velocity_filter_order, 3);
  EXPECT_DOUBLE_EQ(m.sensors().velocity_filter_cutoff_hz, 20.0);
  EXPECT_DOUBLE_EQ(m.gravity()(2), -9.81);
  // The tool point is a fixed segment: 5 segments, 4 joints.
  EXPECT_EQ(m.chain().getNrOfJoints(), 4u);
  EXPECT_EQ(m.chain().getNrOfSegments(), 5u);
}

// docs/robot-parameters.md gives M(0), G(0), ∂G/∂q(0), the holding voltage and the spring
// deflection to 3-4 significant digits.
TEST(RobotModel, HomeValuesMatchTheParameterFile) {
  const auto m = RobotModel::load(reference_yaml());
  ArmDynamics dyn(m);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(4);
  Eigen::MatrixXd M(4, 4), dG(4, 4);
  Eigen::VectorXd G(4);
  dyn.mass_matrix(q0, M);
  dyn.gravity(q0, G);
  dyn.gravity_jacobian(q0, dG);
  Eigen::Matrix4d M_ref;
  M_ref << 1.3096, 0.0007, 0.0013, 0.1169, 0.0007, 1.1374, -0.3329, 0.0004, 0.0013, -0.3329, 0.1722,
      0, 0.1169, 0.0004, 0, 0.0674;
  Eigen::Vector4d G_ref(7.541, 0.029, 0, 3.942);
  Eigen::Matrix4d dG_ref;
  dG_ref << 25.829, 0, 0.029, 0.249, 0, 25.829, -7.541, 0, 0.029, -7.541, 0, 0, 0.249, 0, 0, 0.249;
  for (int r = 0; r < 4; ++r) {
    EXPECT_NEAR(G(r), G_ref(r), 6e-4) << "G(" << r << ")";
    for (int c = 0; c < 4; ++c) {
      EXPECT_NEAR(M(r, c), M_ref(r, c), 6e-5) << "M(" << r << "," << c << ")";
      EXPECT_NEAR(dG(r, c), dG_ref(r, c), 6e-4) << "dG/dq(" << r << "," << c << ")";
    }
  }
  const auto eq = static_equilibrium(m, q0);
  const Eigen::Vector4d u_ref(0.907, 0.004, 0, 0.642);
  const Eigen::Vector4d defl_ref(0.0401, 0.0002, 0, 0.0383);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(eq.u(i), u_ref(i), 6e-4);
    EXPECT_NEAR(eq.x(8 + i) - eq.x(i), defl_ref(i), 6e-5);
  }
}

// The 7-joint series-elastic arm of the LBR iiwa 7 R800 class (models/lbr_sea7.yaml; where each
// figure comes from: docs/robot-parameters.md). Loads with the values the file states, and the
// physics at home hangs together: a symmetric positive definite M, a gravity Jacobian that is
// symmetric (G = dV/dq), springs deflected by G / k_s carrying the load at the holding voltage
// G / V_m, and the arm held there stays put.
TEST(RobotModel, LoadsTheSevenJointArm) {
  const auto m =
      RobotModel::load(std::filesystem::path(JOINTNET_SOURCE_DIR) / "models" / "lbr_sea7.yaml");
  ASSERT_EQ(m.num_joints(), 7);
  EXPECT_EQ(m.name(), "lbr_sea7");
  EXPECT_EQ(m.chain().getNrOfJoints(), 7u);
  EXPECT_EQ(m.chain().getNrOfSegments(), 8u);  // the fixed tool point is a segment
  // The actuator figures derived from the LBR iiwa 7 R800's torque and speed per joint.
  const double tau_max[7] = {176, 176, 110, 110, 110, 40, 40};
  const double speed_deg_s[7] = {98, 98, 100, 130, 140, 180, 180};
  for (int i = 0; i < 7; ++i) {
    SCOPED_TRACE("joint " + std::to_string(i + 1));
    const auto& j = m.joint(i);
    EXPECT_EQ(j.name, "j" + std::to_string(i + 1));
    EXPECT_DOUBLE_EQ(j.voltage_limit, 48.0);
    EXPECT_DOUBLE_EQ(j.gear_ratio, 160.0);
    EXPECT_NEAR(j.voltage_gain * j.voltage_limit, 1.5 * tau_max[i], 1e-9);  // stall torque
    EXPECT_NEAR(j.spring_stiffness * 0.1, tau_max[i], 1e-9);                // 0.1 rad at tau_max
    const double no_load = j.voltage_gain * j.voltage_limit / j.motor_damping;  // rad/s
    EXPECT_NEAR(no_load, 1.3 * speed_deg_s[i] * M_PI / 180.0, 1e-4);
    EXPECT_NEAR(j.motor_inertia / j.motor_damping, 0.006, 1e-6);  // mechanical time constant
    EXPECT_NEAR(j.spring_damping, 0.04 * std::sqrt(j.spring_stiffness * j.motor_inertia), 1e-4);
  }
  ArmDynamics dyn(m);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Zero(7);
  Eigen::MatrixXd M(7, 7), dG(7, 7);
  Eigen::VectorXd G(7);
  dyn.mass_matrix(q0, M);
  dyn.gravity(q0, G);
  dyn.gravity_jacobian(q0, dG);
  EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff(), 1e-4);
  EXPECT_LT((dG - dG.transpose()).cwiseAbs().maxCoeff(), 1e-9);
  // Home leans the upper arm 45 degrees forward: the shoulder pitch carries the arm, the base
  // roll (vertical axis) carries nothing.
  EXPECT_GT(std::abs(G(1)), 20.0);
  EXPECT_LT(std::abs(G(0)), 1e-9);
  const auto eq = static_equilibrium(m, q0);
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(eq.x(14 + i) - eq.x(i), G(i) / m.joint(i).spring_stiffness, 1e-12);
    EXPECT_NEAR(eq.u(i), G(i) / m.joint(i).voltage_gain, 1e-12);
    EXPECT_LT(std::abs(eq.u(i)), m.joint(i).voltage_limit);
  }
  Simulator sim(m, eq.x);
  for (int k = 0; k < 200; ++k) ASSERT_TRUE(sim.advance(eq.u, 1e-3).ok());
  EXPECT_LT((sim.state() - eq.x).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(RobotModel, AnySerialChainLoadsAndSimulates) {
  for (int n : {1, 2, 7}) {
    SCOPED_TRACE(n);
    const auto yaml = write_synthetic_chain(testing::scratch_dir(), n);
    const auto m = RobotModel::load(yaml);
    ASSERT_EQ(m.num_joints(), n);
    const auto lin = linearize_at_home(m);
    EXPECT_EQ(lin.discrete.F.rows(), 4 * n);
    EXPECT_EQ(lin.discrete.H.cols(), n);
    // Held at its equilibrium with the holding voltage, the chain stays put for 0.2 s.
    Simulator sim(m, lin.equilibrium.x);
    for (int k = 0; k < 200; ++k) ASSERT_TRUE(sim.advance(lin.equilibrium.u, 1e-3).ok());
    EXPECT_LT((sim.state() - lin.equilibrium.x).cwiseAbs().maxCoeff(), 1e-8);
    // A kick moves it and it stays finite.
    Eigen::VectorXd u = lin.equilibrium.u;
    u(0) += 2.0;
    for (int k = 0; k < 200; ++k) ASSERT_TRUE(sim.advance(u, 1e-3).ok());
    EXPECT_GT(std::abs(sim.state()(0)), 1e-4);
    EXPECT_TRUE(sim.state().allFinite());
  }
}

TEST(RobotModel, ChainSpecResolvesToALoadableChain) {
  const auto yaml = resolve_robot_spec("chain:7");
  EXPECT_EQ(yaml.filename().string(), "chain_7.yaml");
  EXPECT_EQ(RobotModel::load(yaml).num_joints(), 7);
  // The same bytes every time (another process may be reading them).
  EXPECT_EQ(resolve_robot_spec("chain:7").string(), yaml.string());
  EXPECT_EQ(RobotModel::load(resolve_robot_spec("chain:32")).num_joints(), 32);
  // A file path is returned unchanged.
  EXPECT_EQ(resolve_robot_spec("models/x.yaml").string(), "models/x.yaml");
  for (const char* bad : {"chain:0", "chain:33", "chain:x", "chain:", "chain:-1", "chain:7a"}) {
    SCOPED_TRACE(bad);
    try {
      resolve_robot_spec(bad, "--robot");
      ADD_FAILURE() << "accepted " << bad;
    } catch (const ConfigError& e) {
      EXPECT_THAT(e.what(), AllOf(HasSubstr("--robot"), HasSubstr(bad), HasSubstr("1..32")));
    }
  }
}

// --- Rejections: each names the file, the field and the value ---------------------------------

void expect_rejected(const std::filesystem::path& yaml, const std::vector<std::string>& parts) {
  try {
    (void)RobotModel::load(yaml);
    FAIL() << "loaded a bad description without an error";
  } catch (const ConfigError& e) {
    for (const auto& p : parts) EXPECT_THAT(e.what(), HasSubstr(p));
  }
}

TEST(RobotModelRejects, MissingFile) {
  expect_rejected("/nonexistent/robot.yaml", {"does not exist"});
}

TEST(RobotModelRejects, MissingField) {
  const auto y = edited_robot([](YAML::Node& n) { n["joints"][1].remove("k_s"); });
  expect_rejected(y, {y.string(), "joints[1].k_s", "missing"});
}

TEST(RobotModelRejects, MissingTopLevelField) {
  const auto y = edited_robot([](YAML::Node& n) { n.remove("urdf"); });
  expect_rejected(y, {"urdf", "missing"});
}

TEST(RobotModelRejects, UnknownField) {
  const auto y = edited_robot([](YAML::Node& n) { n["joints"][2]["stiffnes"] = 3.0; });
  expect_rejected(y, {"joints[2].stiffnes", "unknown field"});
}

TEST(RobotModelRejects, UnknownSensorField) {
  const auto y = edited_robot([](YAML::Node& n) { n["sensors"]["link_encoder"]["bitz"] = 12; });
  expect_rejected(y, {"sensors.link_encoder.bitz", "unknown field"});
}

TEST(RobotModelRejects, NonPositiveStiffness) {
  const auto y = edited_robot([](YAML::Node& n) { n["joints"][0]["k_s"] = -5.0; });
  expect_rejected(y, {"joints[0].k_s", "-5", "> 0"});
  const auto z = edited_robot([](YAML::Node& n) { n["joints"][3]["k_s"] = 0.0; });
  expect_rejected(z, {"joints[3].k_s", "> 0"});
}

TEST(RobotModelRejects, NegativeDamping) {
  const auto y = edited_robot([](YAML::Node& n) { n["joints"][0]["d_m"] = -1.0; });
  expect_rejected(y, {"joints[0].d_m", ">= 0"});
}

TEST(RobotModelRejects, NaNAndInfinity) {
  const auto y = edited_robot([](YAML::Node& n) { n["joints"][1]["J_m"] = ".nan"; });
  expect_rejected(y, {"joints[1].J_m", "not a finite number"});
  const auto z = edited_robot([](YAML::Node& n) { n["gravity"][2] = "-.inf"; });
  expect_rejected(z, {"gravity[2]", "not a finite number"});
  const auto w = edited_robot({}, [](std::string& u) {
    replace_once(u, "<mass value=\"3.3268\"/>", "<mass value=\"nan\"/>");
  });
  expect_rejected(w, {"compact_arm.urdf", "link 'link3'.mass.value", "nan", "not a finite number"});
  const auto v = edited_robot({}, [](std::string& u) {
    replace_once(u, "<origin xyz=\"0.09596 0 -0.43043\"", "<origin xyz=\"0.09596 inf -0.43043\"");
  });
  expect_rejected(v, {"joint 'j4'.origin.xyz", "not a finite number"});
}

TEST(RobotModelRejects, NonNumeric) {
  const auto y = edited_robot([](YAML::Node& n) { n["joints"][0]["V_m"] = "eight"; });
  expect_rejected(y, {"joints[0].V_m", "eight"});
}

TEST(RobotModelRejects, NonPositiveMass) {
  const auto y = edited_robot({}, [](std::string& u) {
    replace_once(u, "<mass value=\"2.9687\"/>", "<mass value=\"-2.9687\"/>");
  });
  expect_rejected(y, {"compact_arm.urdf", "link 'link4'.inertial.mass", "-2.9687", "> 0"});
}

TEST(RobotModelRejects, InertiaBreakingTriangleInequality) {
  const auto y = edited_robot({}, [](std::string& u) {
    replace_once(u, "ixx=\"0.061462\" iyy=\"0.061462\" izz=\"0.003000\"",
                 "ixx=\"0.01\" iyy=\"0.01\" izz=\"0.05\"");
  });
  expect_rejected(y, {"link 'link3'.inertial.inertia", "triangle inequality"});
}

TEST(RobotModelRejects, NonSerialTree) {
  const auto y = edited_robot({}, [](std::string& u) {
    replace_once(u, "<link name=\"tool\"/>",
                 "<link name=\"tool\"/><link name=\"extra\"/>"
                 "<joint name=\"branch\" type=\"fixed\"><parent link=\"link2\"/>"
                 "<child link=\"extra\"/></joint>");
  });
  expect_rejected(y, {"link 'link2'", "non-serial tree", "extra"});
}

TEST(RobotModelRejects, JointListDoesNotMatchUrdf) {
  const auto fewer = edited_robot([](YAML::Node& n) { n["joints"].remove(3); });
  expect_rejected(fewer, {"joints", "lists 3 joints", "has 4 revolute joints"});
  const auto renamed = edited_robot([](YAML::Node& n) { n["joints"][2]["name"] = "elbow"; });
  expect_rejected(renamed, {"joints[2].name", "elbow", "j3"});
}

TEST(RobotModelRejects, UnsupportedJointType) {
  const auto y = edited_robot({}, [](std::string& u) {
    replace_once(u, "<joint name=\"j3\" type=\"revolute\">",
                 "<joint name=\"j3\" type=\"prismatic\">");
  });
  expect_rejected(y, {"joint 'j3'.type", "revolute"});
}

TEST(RobotModelRejects, BadUrdf) {
  const auto y = edited_robot({}, [](std::string& u) { u = "<robot name=\"x\"><link name="; });
  expect_rejected(y, {"not a valid URDF", "XML error"});
}

TEST(RobotModelRejects, CutoffAboveNyquist) {
  const auto y =
      edited_robot([](YAML::Node& n) { n["sensors"]["velocity_filter"]["cutoff_hz"] = 600.0; });
  expect_rejected(y, {"sensors.velocity_filter.cutoff_hz", "Nyquist"});
}

}  // namespace
}  // namespace jointnet::plant
