#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "jointnet/designer/analysis.hpp"
#include "jointnet/designer/augmented_model.hpp"
#include "jointnet/designer/lmi_design.hpp"
#include "jointnet/designer/riccati.hpp"
#include "jointnet/designer/weights.hpp"
#include "jointnet/plant/robot_model.hpp"

namespace jointnet::designer {

/// Which gain to design.
enum class Structure { kDecentralized, kCentralizedLmi, kLqr };

std::string to_string(Structure s);
/// Parses "decentralized" | "centralized-lmi" | "lqr"; throws ConfigError otherwise.
Structure parse_structure(const std::string& text);

/// A finished design with its analysis.
struct Design {
  Structure structure = Structure::kDecentralized;
  Eigen::MatrixXd K;             ///< n×5n, u = −K x (per-joint order)
  std::optional<LmiResult> lmi;  ///< the LMI solution (not for kLqr)
  DareResult lqr;                ///< the centralized LQR (DARE of (A, B)): the least H2 cost
  /// The DARE of (A/δ, B/δ): the optimum of the LMI problem without structure (with δ < 1 the
  /// disc constraint of (14) makes the LMI the LQR of the δ-scaled model; equal to `lqr` at δ = 1).
  /// Empty (K.size() == 0) if it could not be computed (very small δ).
  DareResult lqr_delta;
  double lqr_solve_ms = 0.0;
  DesignAnalysis analysis;
};

/// Designs the gain of `structure` for `model` and analyzes it. Runs the controllability check,
/// the DARE (reference and scaling) and, for the LMI structures, design_lmi().
Design design_gains(const AugmentedModel& model, Structure structure, LmiOptions options = {});

/// The augmented model of a robot at its home posture: plant::linearize_at_home at the robot's
/// sample period, then augment() with `weights`.
AugmentedModel augmented_model_for(const plant::RobotModel& robot, const DesignWeights& weights);

}  // namespace jointnet::designer
