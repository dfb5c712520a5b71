// The loop with a loop delay of d samples: closed-loop matrix, frequency-response delay margin,
// brute-force check, linear step response (jointnet/designer/delay.hpp).
#include "jointnet/designer/delay.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <numbers>
#include <string>

#include "jointnet/designer/errors.hpp"

namespace jointnet::designer {
namespace {

using cd = std::complex<double>;
constexpr double kPi = std::numbers::pi;

void check_gain(const AugmentedModel& model, const Eigen::MatrixXd& K) {
  if (K.rows() != model.num_joints || K.cols() != model.num_states() || !K.allFinite())
    throw ConfigError("gain K must be finite and " + std::to_string(model.num_joints) + "x" +
                      std::to_string(model.num_states()) + ", got " + std::to_string(K.rows()) +
                      "x" + std::to_string(K.cols()));
}
void check_delay(int d) {
  if (d < 0) throw ConfigError("loop delay " + std::to_string(d) + " samples: expected >= 0");
}

/// Eigenvalues of L(e^{jω}) = K (e^{jω} I − A)⁻¹ B.
Eigen::VectorXcd loop_eigenvalues(const AugmentedModel& m, const Eigen::MatrixXcd& Kc,
                                  const Eigen::MatrixXcd& Ac, const Eigen::MatrixXcd& Bc,
                                  double w) {
  const int N = m.num_states();
  Eigen::MatrixXcd Z = -Ac;
  Z.diagonal().array() += std::polar(1.0, w);
  const Eigen::MatrixXcd X = Z.partialPivLu().solve(Bc);
  const Eigen::MatrixXcd L = Kc * X;
  (void)N;
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd> es(L, false);
  return es.eigenvalues();
}

/// The magnitudes of loop_eigenvalues sorted descending (continuous in ω as order statistics).
Eigen::VectorXd sorted_magnitudes(const Eigen::VectorXcd& lambda) {
  Eigen::VectorXd s = lambda.cwiseAbs();
  std::sort(s.data(), s.data() + s.size(), std::greater<>());
  return s;
}

}  // namespace

Eigen::MatrixXd delayed_closed_loop(const AugmentedModel& model, const Eigen::MatrixXd& K,
                                    int d) {
  check_gain(model, K);
  check_delay(d);
  const int N = model.num_states(), n = model.num_joints;
  if (d == 0) return model.A - model.B * K;
  const int S = N + n * d;
  Eigen::MatrixXd Ad = Eigen::MatrixXd::Zero(S, S);
  Ad.topLeftCorner(N, N) = model.A;
  Ad.block(0, N + n * (d - 1), N, n) = model.B;  // x(k+1) = A x + B w_d
  Ad.block(N, 0, n, N) = -K;                     // w_1(k+1) = −K x(k)
  for (int j = 1; j < d; ++j)                    // w_{j+1}(k+1) = w_j(k)
    Ad.block(N + n * j, N + n * (j - 1), n, n).setIdentity();
  return Ad;
}

double delayed_spectral_radius(const AugmentedModel& model, const Eigen::MatrixXd& K, int d) {
  const Eigen::MatrixXd Ad = delayed_closed_loop(model, K, d);
  Eigen::EigenSolver<Eigen::MatrixXd> es(Ad, false);
  if (es.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

DelayMargin delay_margin(const AugmentedModel& model, const Eigen::MatrixXd& K,
                         const DelayMarginOptions& options) {
  check_gain(model, K);
  if (options.grid_points < 10 || !(options.omega_min > 0.0) || !(options.omega_min < kPi))
    throw ConfigError("delay_margin: grid_points " + std::to_string(options.grid_points) +
                      " (expected >= 10) and omega_min " + std::to_string(options.omega_min) +
                      " (expected in (0, pi)) rad/sample");
  DelayMargin out;
  const double T = model.period_s;
  if (delayed_spectral_radius(model, K, 0) >= 1.0) {
    out.margin_samples = -1;
    return out;
  }
  const Eigen::MatrixXcd Ac = model.A.cast<cd>(), Bc = model.B.cast<cd>(), Kc = K.cast<cd>();
  const auto mags = [&](double w) { return sorted_magnitudes(loop_eigenvalues(model, Kc, Ac, Bc, w)); };
  const int G = options.grid_points;
  const double lo = std::log(options.omega_min), hi = std::log(kPi);
  double best = std::numeric_limits<double>::infinity();
  double w_prev = options.omega_min;
  Eigen::VectorXd s_prev = mags(w_prev);
  for (int g = 1; g < G; ++g) {
    const double w = std::exp(lo + (hi - lo) * g / (G - 1));
    const Eigen::VectorXd s = mags(w);
    for (int i = 0; i < s.size(); ++i) {
      if ((s_prev[i] - 1.0) * (s[i] - 1.0) > 0.0) continue;
      // Bisection on the i-th largest magnitude − 1 over [w_prev, w].
      double a = w_prev, b = w, fa = s_prev[i] - 1.0;
      for (int it = 0; it < 60; ++it) {
        const double c = 0.5 * (a + b);
        const double fc = mags(c)[i] - 1.0;
        if ((fa > 0.0) == (fc > 0.0)) {
          a = c;
          fa = fc;
        } else {
          b = c;
        }
      }
      const double wc = 0.5 * (a + b);
      const Eigen::VectorXcd lambda = loop_eigenvalues(model, Kc, Ac, Bc, wc);
      int pick = 0;
      for (int k = 1; k < lambda.size(); ++k)
        if (std::abs(std::abs(lambda[k]) - 1.0) < std::abs(std::abs(lambda[pick]) - 1.0)) pick = k;
      double phase = std::arg(lambda[pick]) - kPi;  // ωd ≡ arg λ − π (mod 2π)
      phase = std::fmod(phase, 2.0 * kPi);
      if (phase < 0.0) phase += 2.0 * kPi;
      const double dc = phase / wc;
      ++out.crossings;
      if (dc < best) {
        best = dc;
        out.crossover_rad = wc;
        out.phase_margin_deg = phase * 180.0 / kPi;
      }
    }
    w_prev = w;
    s_prev = s;
  }
  out.critical_delay_samples = best;
  if (std::isinf(best)) {
    out.margin_samples = std::numeric_limits<int>::max();
    out.critical_delay_s = best;
    out.margin_s = best;
    return out;
  }
  out.margin_samples = static_cast<int>(std::ceil(best)) - 1;  // largest integer < d*
  out.crossover_hz = out.crossover_rad / (2.0 * kPi * T);
  out.margin_s = out.margin_samples * T;
  out.critical_delay_s = best * T;
  return out;
}

int delay_margin_brute_force(const AugmentedModel& model, const Eigen::MatrixXd& K,
                             int max_samples, std::vector<double>* radii) {
  check_gain(model, K);
  if (max_samples < 0)
    throw ConfigError("delay_margin_brute_force: max_samples " + std::to_string(max_samples) +
                      " (expected >= 0)");
  if (radii) radii->clear();
  for (int d = 0; d <= max_samples; ++d) {
    const double rho = delayed_spectral_radius(model, K, d);
    if (radii) radii->push_back(rho);
    if (!(rho < 1.0)) return d - 1;
  }
  return max_samples;
}

DelayedResponse delayed_step_response(const AugmentedModel& model, const Eigen::MatrixXd& K,
                                      int d, const std::vector<double>& step_rad, int ticks,
                                      double feedforward) {
  check_gain(model, K);
  check_delay(d);
  const int n = model.num_joints, N = model.num_states();
  if (ticks < 1) throw ConfigError("delayed_step_response: ticks " + std::to_string(ticks) + " (expected >= 1)");
  if (static_cast<int>(step_rad.size()) != n)
    throw ConfigError("delayed_step_response: " + std::to_string(step_rad.size()) +
                      " step sizes for " + std::to_string(n) + " joints");
  if (!std::isfinite(feedforward)) throw ConfigError("delayed_step_response: feedforward is not finite");
  Eigen::VectorXd r(n);
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(step_rad[static_cast<std::size_t>(i)]))
      throw ConfigError("delayed_step_response: step of joint " + std::to_string(i + 1) + " is not finite");
    r[i] = step_rad[static_cast<std::size_t>(i)];
  }
  // v(k) = −K x(k) + f·Kpm·r: the feedforward term per joint (constant for a step).
  Eigen::VectorXd ff(n);
  for (int i = 0; i < n; ++i) ff[i] = feedforward * K(i, per_joint_index(i, 2)) * r[i];
  const Eigen::VectorXd Brr = model.Br * r;
  DelayedResponse out;
  out.t_s.resize(static_cast<std::size_t>(ticks));
  out.q.resize(ticks, n);
  out.u.resize(ticks, n);
  out.r = r.transpose().replicate(ticks, 1);
  std::vector<Eigen::VectorXd> history(static_cast<std::size_t>(d + 1), Eigen::VectorXd::Zero(n));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(N);
  for (int k = 0; k < ticks; ++k) {
    out.t_s[static_cast<std::size_t>(k)] = k * model.period_s;
    for (int i = 0; i < n; ++i) out.q(k, i) = x[per_joint_index(i, 0)];
    // history[k mod (d+1)] = v(k); u(k) = v(k − d) (zero before the run: the equilibrium).
    history[static_cast<std::size_t>(k % (d + 1))] = -K * x + ff;
    const Eigen::VectorXd& u = k >= d ? history[static_cast<std::size_t>((k - d) % (d + 1))]
                                      : Eigen::VectorXd::Zero(n).eval();
    out.u.row(k) = u.transpose();
    x = model.A * x + model.B * u + Brr;
  }
  return out;
}

}  // namespace jointnet::designer
