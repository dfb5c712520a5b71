#pragma once

#include <Eigen/Core>
#include <string>

#include "jointnet/designer/augmented_model.hpp"

namespace jointnet::designer {

/// Structure imposed on the LMI variables P and Y (paper section III).
enum class LmiStructure {
  kDecentralized,  ///< P block-diagonal (5×5 blocks), Y block-diagonal (1×5 blocks): K as eq. (9)
  kCentralized,    ///< P, Y full: the same LMI without structure (its K equals the LQR gain)
};

/// How LMI (14) is handed to the solver (both are exactly equivalent in exact arithmetic).
enum class LmiFormulation {
  /// After the congruence [[I, −I], [0, I]] and a 1/√T scaling of the first block row: every
  /// block is of the order of P, differences A − I are formed without cancellation.
  kConditioned,
  /// (14) literally: [[P − βI, (AP − BY)/δ], [·, P]]; its Schur complement is O(T) smaller
  /// than its blocks at T = 1 ms. Kept for comparison.
  kLiteral,
};

/// Options of the SDP solve.
struct LmiOptions {
  LmiStructure structure = LmiStructure::kDecentralized;
  LmiFormulation formulation = LmiFormulation::kConditioned;
  /// Diagonal state scaling S (x = S x̂, length 5n, > 0), or empty for the automatic scaling
  /// (square roots of the diagonal of the LQR closed-loop covariance).
  Eigen::VectorXd state_scaling;
  double objective_scale = 0.0;  ///< the objective is divided by this (0: the LQR H2 cost)
  int max_iterations = 100;      ///< CSDP maxiter
  double tolerance = 1e-8;       ///< CSDP axtol, atytol, objtol
  /// Relative tolerance of the verification: λ_min(LMI)/‖LMI‖ ≥ −verify_tol for both LMIs.
  double verify_tol = 1e-7;
  double timeout_s = 120.0;  ///< the solver child is killed after this wall time
  /// On CSDP code 3 ("solved with reduced accuracy"), solve once more with the states scaled by
  /// the first answer's covariance bound and the objective by its value.
  bool rescale_retry = true;
  /// Accept a CSDP code 3 answer (after the retry) if it passes the verification and its
  /// relative duality gap is below 1e-4; the status then says so. Off: code 3 is an error.
  bool accept_reduced_accuracy = false;
};

/// What the SDP solver did and how the answer was verified.
struct LmiSolveInfo {
  int decision_variables = 0;     ///< 90 for the decentralized 4-joint arm
  int solver_code = -1;           ///< CSDP's easy_sdp return code (0 = success)
  std::string solver_status;      ///< CSDP's own words for the code
  int iterations = 0;             ///< CSDP interior-point iterations (all attempts)
  int attempts = 1;               ///< 2 when the rescaled retry ran
  double solve_ms = 0.0;          ///< wall time of the CSDP solve (child process incl. fork)
  double csdp_ms = 0.0;           ///< the part spent inside the child (data + easy_sdp)
  double primal_objective = 0.0;  ///< CSDP's (scaled) objectives
  double dual_objective = 0.0;
  double lmi14_min_eig_rel = 0.0;  ///< λ_min/‖·‖ of LMI (14) at the solution, original variables
  double lmi19_min_eig_rel = 0.0;         ///< λ_min/‖·‖ of LMI (19)
  double scaled_lmi14_min_eig_rel = 0.0;  ///< the same for the solver's (scaled) form of (14)
  double spectral_radius = 0.0;           ///< of A − B K
  std::string solver_output;              ///< CSDP's captured stdout
};

/// Result of the LMI-LQR design (eqs. 14, 19, 20, 21).
struct LmiResult {
  Eigen::MatrixXd K;  ///< n×5n gain, u = −K x (per-joint order); exactly block-diagonal when
                      ///< decentralized
  Eigen::MatrixXd P;  ///< 5n×5n covariance bound
  Eigen::MatrixXd Y;  ///< n×5n, Y = K P
  Eigen::MatrixXd X;  ///< n×n
  double objective = 0.0;  ///< tr(QP) + tr(X) (original units)
  LmiSolveInfo info;
};

/// Number of decision variables: decentralized n·15 + n·5 + n(n+1)/2, centralized
/// N(N+1)/2 + nN + n(n+1)/2 with N = 5n.
int lmi_decision_variables(int num_joints, LmiStructure structure);

/// Solves   min tr(QP) + tr(X)   s.t.
///   [[P − βI, (AP − BY)/δ], [(AP − BY)ᵀ/δ, P]] ⪰ 0      (14)
///   [[X, R^{1/2} Y], [Yᵀ R^{1/2}, P]] ⪰ 0                 (19)
/// on CSDP and returns K = Y P⁻¹ (21).
///
/// Numerics: the states are scaled (x = S x̂), the objective normalized, and (14) is handed to
/// the solver after the exact congruence [[I, −I], [0, I]] and a 1/√T scaling of the first block
/// row/column, so every block is of order P even at T = 1 ms (the unscaled form differs by O(T)
/// between large entries). Every answer is verified on the ORIGINAL LMIs (minimum eigenvalues)
/// and by the closed-loop spectral radius < δ.
///
/// CSDP runs in a forked child process that returns the solution over a pipe: CSDP calls exit()
/// on bad input and on allocation failure, prints to stdout and reads ./param.csdp; in the child
/// it runs in a private temporary folder with our own param.csdp, its stdout is captured, and an
/// exit(), a crash or a hang (timeout_s) becomes a SolverError instead of taking the caller down.
///
/// Throws ConfigError on bad options, InfeasibleError when CSDP reports the LMI infeasible
/// (code 1/2, e.g. δ too small; the message carries CSDP's certificate line), SolverError with
/// CSDP's code and words on any other failure (codes 4-9; code 3 unless accepted, see
/// LmiOptions), when CSDP exits/crashes/times out, or when the verification fails (code 100 for
/// a code-0 answer that fails it).
LmiResult design_lmi(const AugmentedModel& model, const LmiOptions& options = {});

std::string csdp_status_text(int code);

}  // namespace jointnet::designer
