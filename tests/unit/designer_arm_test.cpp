// The designer on the CompAct arm (models/compact_arm.yaml): the paper's Table I, the
// centralized-LMI = DARE equivalence, the Kz pattern and the analysis.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>

#include "jointnet/designer/design.hpp"
#include "jointnet/designer/errors.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/plant/robot_model.hpp"

namespace jd = jointnet::designer;

namespace {

const std::filesystem::path kArm = std::filesystem::path(JOINTNET_SOURCE_DIR) / "models" /
                                   "compact_arm.yaml";

struct ArmFixture {
  jd::AugmentedModel model;
  jd::Design decentralized;
};

const ArmFixture& arm() {
  static const ArmFixture f = [] {
    const auto robot = jointnet::plant::RobotModel::load(kArm);
    const auto weights = jd::load_design_weights(kArm, robot.num_joints());
    ArmFixture a;
    a.model = jd::augmented_model_for(robot, weights);
    a.decentralized = jd::design_gains(a.model, jd::Structure::kDecentralized);
    return a;
  }();
  return f;
}

// The paper's Table I (joint, Kp, Kd, Kpm, Kdm, Kz).
constexpr double kTableI[4][5] = {{-8.24, 5.72, 103.57, 0.58, -0.5},
                                  {-196.08, 11.45, 277.07, 1.43, -0.34},
                                  {-275.9, 3.94, 358.15, 1.79, -0.34},
                                  {-73.76, 0.51, 147.38, 0.8, -0.49}};

}  // namespace

TEST(DesignerArm, ReproducesTableIWithinThreePercent) {
  const auto& d = arm().decentralized;
  ASSERT_EQ(d.K.rows(), 4);
  ASSERT_TRUE(d.lmi.has_value());
  EXPECT_EQ(d.lmi->info.decision_variables, 90);
  EXPECT_EQ(d.lmi->info.solver_code, 0) << d.lmi->info.solver_status;
  const auto gains = jd::gains_from_matrix(d.K);
  for (int i = 0; i < 4; ++i) {
    const auto g = gains.joints[static_cast<std::size_t>(i)].as_array();
    for (int c = 0; c < 5; ++c) {
      const double paper = kTableI[i][c];
      const double ours = g[static_cast<std::size_t>(c)];
      std::cout << "joint " << i + 1 << " gain " << c << ": ours " << ours << " paper " << paper
                << " rel " << (ours - paper) / std::abs(paper) << "\n";
      EXPECT_EQ(std::signbit(ours), std::signbit(paper)) << "joint " << i + 1 << " gain " << c;
      // Table I is printed to 2 decimals: allow 3% or half a unit of its last digit.
      EXPECT_LE(std::abs(ours - paper), std::max(0.03 * std::abs(paper), 0.005))
          << "joint " << i + 1 << " gain " << c << ": ours " << ours << ", paper " << paper;
    }
  }
}
