#include "jointnet/designer/analysis.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "jointnet/designer/errors.hpp"
#include "jointnet/designer/riccati.hpp"

namespace jointnet::designer {
namespace {

void check_gain(const AugmentedModel& model, const Eigen::MatrixXd& K) {
  if (K.rows() != model.num_joints || K.cols() != model.num_states() || !K.allFinite()) {
    throw ConfigError("gain K must be finite and " + std::to_string(model.num_joints) + "x" +
                      std::to_string(model.num_states()) + ", got " + std::to_string(K.rows()) +
                      "x" + std::to_string(K.cols()));
  }
}

}  // namespace

double h2_cost(const AugmentedModel& model, const Eigen::MatrixXd& K) {
  check_gain(model, K);
  const int N = model.num_states();
  const Eigen::MatrixXd Acl = model.A - model.B * K;
  const Eigen::MatrixXd P =
      solve_discrete_lyapunov(Acl, model.beta * Eigen::MatrixXd::Identity(N, N));
  return (model.Q * P).trace() + (model.R * K * P * K.transpose()).trace();
}

double spectral_radius(const AugmentedModel& model, const Eigen::MatrixXd& K) {
  check_gain(model, K);
  Eigen::EigenSolver<Eigen::MatrixXd> es(model.A - model.B * K, false);
  if (es.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

std::vector<ClosedLoopMode> closed_loop_modes(const AugmentedModel& model,
                                              const Eigen::MatrixXd& K) {
  check_gain(model, K);
  Eigen::EigenSolver<Eigen::MatrixXd> es(model.A - model.B * K, false);
  std::vector<ClosedLoopMode> modes;
  for (int i = 0; i < es.eigenvalues().size(); ++i) {
    const std::complex<double> z = es.eigenvalues()(i);
    if (z.imag() < 0.0) continue;
    ClosedLoopMode m;
    m.z = z;
    const std::complex<double> s = std::log(z) / model.period_s;
    const double wn = std::abs(s);
    m.frequency_hz = wn / (2.0 * std::numbers::pi);
    m.damping = wn > 0.0 ? -s.real() / wn : std::numeric_limits<double>::quiet_NaN();
    modes.push_back(m);
  }
  std::sort(modes.begin(), modes.end(), [](const ClosedLoopMode& a, const ClosedLoopMode& b) {
    return a.frequency_hz < b.frequency_hz;
  });
  return modes;
}

Eigen::VectorXd step_settling_time_s(const AugmentedModel& model, const Eigen::MatrixXd& K,
                                     double tolerance, double horizon_s) {
  check_gain(model, K);
  if (!(tolerance > 0.0 && tolerance < 1.0))
    throw ConfigError("settling tolerance must be in (0, 1), got " + std::to_string(tolerance));
  if (!(horizon_s > 0.0 && std::isfinite(horizon_s)))
    throw ConfigError("settling horizon must be > 0 s, got " + std::to_string(horizon_s));
  if (spectral_radius(model, K) >= 1.0)
    throw InfeasibleError("the closed loop A - BK is not stable: no settling time");
  const int n = model.num_joints;
  const double T = model.period_s;
  const Eigen::MatrixXd Acl = model.A - model.B * K;
  // Final values of every joint's q for every joint's unit step: (I − Acl) x∞ = B_r.
  const Eigen::MatrixXd I_minus_Acl = -(model.A_minus_I - model.B * K);
  const Eigen::MatrixXd x_inf = I_minus_Acl.partialPivLu().solve(model.Br);
  const auto steps = static_cast<long long>(std::ceil(horizon_s / T));
  // Every joint's step at once: column i of X is the state after a step of r_i alone.
  Eigen::MatrixXd X = Eigen::MatrixXd::Zero(model.num_states(), n);
  std::vector<long long> last_out(static_cast<std::size_t>(n), 0);  // k = 0: q = 0 is outside
  for (long long k = 1; k <= steps; ++k) {
    X = Acl * X + model.Br;
    for (int i = 0; i < n; ++i) {
      const int qi = per_joint_index(i, 0);
      if (std::abs(X(qi, i) - x_inf(qi, i)) > tolerance * std::abs(x_inf(qi, i)))
        last_out[static_cast<std::size_t>(i)] = k;
    }
  }
  Eigen::VectorXd out(n);
  for (int i = 0; i < n; ++i) {
    const long long k = last_out[static_cast<std::size_t>(i)];
    out(i) = k == steps ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(k + 1) * T;
  }
  return out;
}

Eigen::VectorXd reference_bandwidth_hz(const AugmentedModel& model, const Eigen::MatrixXd& K) {
  check_gain(model, K);
  const int n = model.num_joints;
  const int N = model.num_states();
  const double T = model.period_s;
  // Hessenberg form Acl = Q H Qᵀ: each frequency then costs one O(N²) Hessenberg solve.
  const Eigen::HessenbergDecomposition<Eigen::MatrixXd> hd(model.A - model.B * K);
  const Eigen::MatrixXd Hm = hd.matrixH();
  const Eigen::MatrixXd Qm = hd.matrixQ();
  const Eigen::MatrixXd QtBr = Qm.transpose() * model.Br;
  Eigen::MatrixXd Crow(n, N);  // rows of Q that give q_i
  for (int i = 0; i < n; ++i) Crow.row(i) = Qm.row(per_joint_index(i, 0));
  // |G_ii(e^{jωT})| for all i at once.
  auto gains = [&](double f_hz) {
    using cd = std::complex<double>;
    const cd z = std::polar(1.0, 2.0 * std::numbers::pi * f_hz * T);
    Eigen::MatrixXcd M = -Hm.cast<cd>();
    M.diagonal().array() += z;
    Eigen::MatrixXcd Y = QtBr.cast<cd>();
    for (int k = 0; k + 1 < N; ++k) {  // Gaussian elimination with pivoting, Hessenberg
      if (std::abs(M(k + 1, k)) > std::abs(M(k, k))) {
        M.row(k).swap(M.row(k + 1));
        Y.row(k).swap(Y.row(k + 1));
      }
      if (M(k + 1, k) == cd(0.0)) continue;
      const cd l = M(k + 1, k) / M(k, k);
      M.row(k + 1).tail(N - k) -= l * M.row(k).tail(N - k);
      Y.row(k + 1) -= l * Y.row(k);
    }
    M.triangularView<Eigen::Upper>().solveInPlace(Y);
    Eigen::VectorXd g(n);
    for (int i = 0; i < n; ++i) g(i) = std::abs((Crow.row(i).cast<cd>() * Y.col(i))(0));
    return g;
  };
  const Eigen::VectorXd dc = gains(0.0);
  const double nyquist = 0.5 / T;
  Eigen::VectorXd bw = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  const int steps = 300;
  const double f_lo = 1e-3;
  double f_prev = 0.0;
  Eigen::VectorXd g_prev = dc;
  for (int s = 0; s <= steps; ++s) {
    const double f = f_lo * std::pow(nyquist * 0.999 / f_lo, static_cast<double>(s) / steps);
    const Eigen::VectorXd g = gains(f);
    for (int i = 0; i < n; ++i) {
      if (!std::isnan(bw(i))) continue;
      const double target = dc(i) / std::sqrt(2.0);
      if (g(i) < target && g_prev(i) >= target) {
        double a = f_prev, b = f;  // bisection on the crossing
        for (int it = 0; it < 40; ++it) {
          const double mid = 0.5 * (a + b);
          (gains(mid)(i) >= target ? a : b) = mid;
        }
        bw(i) = 0.5 * (a + b);
      }
    }
    if (bw.array().isNaN().count() == 0) break;
    f_prev = f;
    g_prev = g;
  }
  return bw;
}

DesignAnalysis analyze(const AugmentedModel& model, const Eigen::MatrixXd& K,
                       const Eigen::MatrixXd& K_lqr) {
  DesignAnalysis a;
  a.h2_cost = h2_cost(model, K);
  a.lqr_h2_cost = h2_cost(model, K_lqr);
  a.cost_ratio = a.h2_cost / a.lqr_h2_cost;
  a.spectral_radius = spectral_radius(model, K);
  a.modes = closed_loop_modes(model, K);
  a.bandwidth_hz = reference_bandwidth_hz(model, K);
  return a;
}

}  // namespace jointnet::designer
