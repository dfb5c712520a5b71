#pragma once
/// Gain sets: where they come from (a gains file or a design of weights), and the weight
/// overrides of `--set`.

#include <string>
#include <vector>

#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/designer/weights.hpp"
#include "jointnet/plant/robot_model.hpp"

namespace jointnet::designer {

/// Applies `--set` overrides to design weights for n joints. `spec` is a comma-separated list of
/// KEY=VALUES where a value list continues over the following commas until the next KEY=:
///   Q1..Q5  the diagonal of the Q block of q, q̇, θ, θ̇, z (the robot YAML's q_link_position,
///           q_link_velocity, q_motor_position, q_motor_velocity, q_integrator): n values or one
///           value for every joint;
///   R       the diagonal of R (n values or one);
///   beta, delta  one value each;
///   integrator_on  motor_position (the paper's eq. 5) | link_position (z += r − q: the link
///           settles on its reference despite the spring's gravity deflection).
/// e.g. "Q5=2,R=1,1,1,1" sets every integrator weight to 2 and R = I. The result is validated
/// (validate_weights). Throws ConfigError naming the key and value on an unknown key, a wrong
/// count, a non-number or weights that fail validation.
DesignWeights apply_weight_overrides(DesignWeights weights, const std::string& spec,
                                     int num_joints);

/// The design choices every command that designs takes (`jointnet design`, `run`, `swap`, `bench
/// delay`, `bench latency`), filled by one CLI helper (deploy/cli/design_options.hpp). The default
/// is the paper's design (the LMI-LQR).
struct DesignChoice {
  Method method = Method::kLmi;       ///< `--method` / `--design-method`
  H2Start h2_start = H2Start::kAuto;  ///< `--h2-start` (structured-h2)
  int delay_samples = 0;              ///< `--design-delay D` (structured-h2; 0..200 samples)
  bool with_estimator = false;        ///< `--design-with-estimator` (structured-h2)
  bool link_velocity = true;          ///< false: `--no-link-velocity`, Kd = 0 (structured-h2)

  /// True for the paper's design: the LMI with none of the structured-h2 options.
  bool is_default() const;
  /// e.g. "lmi", "structured-h2, 5 samples of command delay, the velocity estimator, Kd = 0".
  std::string describe() const;
};

/// The DesignOptions of `choice` for `robot`: with `with_estimator`, the Butterworth coefficients
/// of the robot's velocity estimator (its sensors: order, cutoff, at its sample period). Throws
/// ConfigError naming the option and value when the choice is not valid (check_design_options).
DesignOptions design_options_for(const plant::RobotModel& robot, const DesignChoice& choice);

/// The same checks without a robot, for a command that runs something before it designs (`bench
/// latency`'s ping-pong floor): throws ConfigError naming the option and value.
void check_design_choice(const DesignChoice& choice);

/// Where a gain set comes from (`jointnet run`, `jointnet swap`, `jointnet run --swap-*`, the
/// designer node, `bench delay`): at most one of a gains file, or a design from weights (a YAML
/// with a `design:` section, default the robot YAML's) with optional `--set` overrides. All
/// empty: the design of the robot YAML's own weights.
struct GainSource {
  std::string gains_file;    ///< jointnet-gains-1 YAML; if set, weights_file and set must be empty
  std::string weights_file;  ///< YAML with a design: section; empty: the robot YAML
  std::string set;           ///< apply_weight_overrides spec; may be empty
  /// How a design computes the gains (`--method` / `--design-method` and the structured-h2
  /// options); only the default with a gains file.
  DesignChoice design{};
};

/// The one way jointnet loads or designs a gain set: loads the gains file, or designs the
/// decentralized gains as source.design says (the LMI-LQR, or structured-H2; CSDP runs in a
/// forked child, so call this before any DDS thread exists) for `robot` (loaded from `robot_path`).
/// A design sets every field of the GainSet, integrator_on included (from the weights'
/// integrator_on), so the agents integrate what the design assumed. Throws ConfigError naming the
/// file/field/value on a bad file, a wrong joint count, a period other than the robot's,
/// conflicting sources, or a design failure.
GainSet gain_set_for(const plant::RobotModel& robot, const std::string& robot_path,
                     const GainSource& source);

/// The 5n gains of a set, joint 1's [Kp, Kd, Kpm, Kdm, Kz] first (the order check_swap takes).
std::vector<double> flatten(const GainSet& set);

}  // namespace jointnet::designer
