#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>

namespace jointnet::designer {

/// Which position the integrator of eq. (5) accumulates the error of: z(k+1) = z(k) + r − E x̃.
enum class IntegratorOn { kMotorPosition, kLinkPosition };

std::string to_string(IntegratorOn on);

/// The LQR design weights of the paper (section IV-B), in ORIGINAL state order
/// [q; q̇; θ; θ̇; z] (each block n long).
struct DesignWeights {
  Eigen::MatrixXd Q;       ///< 5n×5n state penalty, symmetric positive semidefinite
  Eigen::MatrixXd R;       ///< n×n input penalty (1/V²), symmetric positive definite
  double beta = 0.01;      ///< noise variance β of eq. (12), > 0
  double delta = 0.99999;  ///< LMI disc radius δ of eq. (14), in (0, 1]
  IntegratorOn integrator = IntegratorOn::kMotorPosition;
};

/// The defaults of the paper for n joints: Q = diag{10·Q1, 0.1·Q2, 10·Q3, 0.1·Q4, 0.5·Q5},
/// Q1 = [1, 1, 1, 0.1], Q2..Q5 = ones, R = diag{2, 4, 4, 2}, β = 0.01, δ = 0.99999, integrator on
/// the motor position. For n ≠ 4 the four-joint patterns of Q1 and R repeat (joint i takes entry
/// i mod 4), matching the synthetic chains built from the CompAct arm's per-joint parameters.
/// Throws ConfigError if n < 1.
DesignWeights default_weights(int num_joints);

/// Reads the top-level `design:` section of a robot YAML; absent keys (or an absent section) take
/// the defaults of default_weights(). Schema (every key optional):
///
///     design:
///       q_link_position:  [10, 10, 10, 1]     # n values, or one value for every joint
///       q_link_velocity:  [0.1, 0.1, 0.1, 0.1]
///       q_motor_position: [10, 10, 10, 10]
///       q_motor_velocity: [0.1, 0.1, 0.1, 0.1]
///       q_integrator:     [0.5, 0.5, 0.5, 0.5]
///       r:                [2, 4, 4, 2]
///       beta: 0.01
///       delta: 0.99999
///       integrator_on: motor_position         # motor_position | link_position
///
/// Throws ConfigError naming the file, the field and the value on: unknown keys, wrong list
/// lengths, non-numbers, NaN/inf, negative Q entries, non-positive r, β ≤ 0, δ outside (0, 1].
DesignWeights load_design_weights(const std::filesystem::path& yaml_path, int num_joints);

/// Checks the weights for n joints: Q 5n×5n symmetric PSD, R n×n symmetric PD, finite, β > 0,
/// δ ∈ (0, 1]. Throws ConfigError saying which and by how much. `source` names where they came
/// from.
void validate_weights(const DesignWeights& weights, int num_joints,
                      const std::string& source = "design weights");

}  // namespace jointnet::designer
