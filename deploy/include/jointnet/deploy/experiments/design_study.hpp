#pragma once
/// `jointnet design`: the decentralized LMI-LQR gains of the paper (section III) for a robot, with
/// the centralized LMI and the DARE LQR as references, their analysis (H2 cost, price of
/// decentralization, closed-loop modes, bandwidth) and optionally the delay margins (ideal
/// sensors, and with the plant's velocity estimator). The design itself is the designer
/// library's (jointnet/designer/design.hpp); this is its report.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <vector>

#include "jointnet/designer/delay.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gain_source.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/designer/weights.hpp"

namespace jointnet::deploy {

/// What `jointnet design` takes.
struct DesignStudyOptions {
  std::string robot;                        ///< robot YAML (its design: section: the weights)
  std::string structure = "decentralized";  ///< decentralized | centralized-lmi | lqr
  bool accept_near_optimal = false;         ///< accept a verified CSDP "reduced accuracy" answer
  bool delay_margin = false;                ///< also compute the delay margins
  /// --method (lmi | structured-h2, decentralized only), --h2-start, --design-delay,
  /// --design-with-estimator, --no-link-velocity (the last three structured-h2 only).
  designer::DesignChoice design;
  /// Also design and analyse, side by side, the LMI gain, the structured-H2 gain and the
  /// centralized LQR (delay margins included).
  bool compare = false;
};

/// One delay margin of the design.
struct DelayMarginReport {
  std::string loop;  ///< "ideal_sensors" or "velocity_estimator"
  designer::DelayMargin margin;
  int brute_force = -2;  ///< the brute-force margin (−2: not computed, the margin is not finite)
};

/// One gain of the side-by-side comparison (`--compare`).
struct ComparedGain {
  std::string name;  ///< "lmi", "structured-h2", "lqr"
  Eigen::MatrixXd K;
  designer::DesignAnalysis analysis;
  std::vector<DelayMarginReport> margins;  ///< ideal sensors, velocity estimator
  double design_ms = 0.0;                  ///< the method's own solve time
};

/// The slowest closed-loop modes: time constant τ = −T / ln|z| (s), largest first.
struct SlowMode {
  double time_constant_s = 0.0;
  double frequency_hz = 0.0;
  double damping = 0.0;
};
/// The `count` slowest modes of an analysis (by time constant).
std::vector<SlowMode> slowest_modes(const designer::DesignAnalysis& analysis, double period_s,
                                    int count);

/// A design and what it is.
struct DesignStudy {
  std::string robot;  ///< the robot's name
  int num_joints = 0;
  designer::Structure structure = designer::Structure::kDecentralized;
  designer::DesignWeights weights;
  designer::AugmentedModel model;
  designer::Design design;
  bool decentralized_gain = true;  ///< K is block diagonal (a gains file can hold it)
  std::string solver_status;       ///< CSDP's status, or the DARE's convergence
  double solve_ms = 0.0;
  int decision_variables = 0;              ///< 0 for the DARE
  std::vector<DelayMarginReport> margins;  ///< with delay_margin
  std::vector<ComparedGain> comparison;    ///< with compare: lmi, structured-h2, lqr
  int design_delay = 0;                    ///< as designed (options)
  bool with_estimator = false;
};

/// Designs and analyses. Throws ConfigError on a bad robot or structure, SolverError /
/// InfeasibleError when the design fails.
DesignStudy run_design_study(const DesignStudyOptions& options);

/// The report as `jointnet design` prints it.
void print_design_study(std::ostream& out, const DesignStudy& study);

/// The design report as JSON (--json).
nlohmann::json design_json(const DesignStudy& study);

/// The augmented, permuted model {T, A, B, Br, Q, R, beta, delta, ...} as JSON (--export-model).
nlohmann::json model_json(const DesignStudy& study);

/// The per-joint gains file of the design (--gains-out). Throws ConfigError when the gain is
/// centralized (a gains file holds per-joint gains only).
designer::GainSet design_gain_set(const DesignStudy& study);

/// Writes `j` to `path` (numbers that read back to the same double). Throws ConfigError naming
/// the file.
void write_json_file(const std::filesystem::path& path, const nlohmann::json& j);

}  // namespace jointnet::deploy
