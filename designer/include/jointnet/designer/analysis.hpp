#pragma once

#include <Eigen/Core>
#include <complex>
#include <vector>

#include "jointnet/designer/augmented_model.hpp"

namespace jointnet::designer {

/// One closed-loop mode, from z to s = ln(z)/T.
struct ClosedLoopMode {
  std::complex<double> z;   ///< eigenvalue of A − BK
  double frequency_hz = 0;  ///< natural frequency |s|/(2π)
  double damping = 0;       ///< damping ratio −Re(s)/|s| (1 for a real pole, NaN at s = 0)
};

/// H2 cost of a gain: P_true = (A − BK) P_true (A − BK)ᵀ + βI (discrete Lyapunov) and
/// J = tr(Q P_true) + tr(R K P_true Kᵀ).  K n×5n.  Throws InfeasibleError if A − BK is unstable.
double h2_cost(const AugmentedModel& model, const Eigen::MatrixXd& K);

/// Spectral radius of A − BK.
double spectral_radius(const AugmentedModel& model, const Eigen::MatrixXd& K);

/// Closed-loop modes of A − BK, sorted by natural frequency (conjugate pairs reported once,
/// with Im z ≥ 0).
std::vector<ClosedLoopMode> closed_loop_modes(const AugmentedModel& model,
                                              const Eigen::MatrixXd& K);

/// Closed-loop −3 dB bandwidth (Hz) from reference r_i (through B_r, the integrator) to the link
/// position q_i of each joint: the lowest frequency where |G_ii(e^{jωT})| falls below
/// |G_ii(1)|/√2, on the discrete model. NaN if the gain never falls that far below Nyquist.
Eigen::VectorXd reference_bandwidth_hz(const AugmentedModel& model, const Eigen::MatrixXd& K);

/// The designed settling time (s) of each joint: after a unit step of reference r_i alone at
/// k = 0, on the discrete linear closed loop x(k+1) = (A − BK) x(k) + B_r r (per-joint order,
/// from x = 0), the time from the step until the link position q_i stays within ±`tolerance` of
/// the change to its final value q_i(∞) = C_i (I − A + BK)⁻¹ B_r e_i (the classical 2 % settling
/// time with the default). K n×5n; tolerance in (0, 1); horizon_s > 0 the longest time simulated.
/// NaN for a joint that has not settled within horizon_s. Throws ConfigError on a bad K, tolerance
/// or horizon, InfeasibleError if A − BK is not stable.
Eigen::VectorXd step_settling_time_s(const AugmentedModel& model, const Eigen::MatrixXd& K,
                                     double tolerance = 0.02, double horizon_s = 30.0);

/// Everything reported with a design.
struct DesignAnalysis {
  double h2_cost = 0.0;          ///< of this gain
  double lqr_h2_cost = 0.0;      ///< of the centralized LQR (DARE) gain
  double cost_ratio = 0.0;       ///< h2_cost / lqr_h2_cost ("price of decentralization")
  double spectral_radius = 0.0;  ///< of A − BK
  std::vector<ClosedLoopMode> modes;
  Eigen::VectorXd bandwidth_hz;  ///< per joint
};

/// Computes the analysis of gain K (n×5n) given the LQR reference gain K_lqr (n×5n).
DesignAnalysis analyze(const AugmentedModel& model, const Eigen::MatrixXd& K,
                       const Eigen::MatrixXd& K_lqr);

}  // namespace jointnet::designer
