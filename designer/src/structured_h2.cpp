// Structured-optimal H2 gains by BFGS on the free gains (jointnet/designer/structured_h2.hpp).
#include "jointnet/designer/structured_h2.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <limits>
#include <sstream>
#include <vector>

#include "jointnet/designer/errors.hpp"
#include "jointnet/designer/riccati.hpp"

namespace jointnet::designer {
namespace {

using Clock = std::chrono::steady_clock;

std::string dims(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + "x" + std::to_string(m.cols());
}

void check_problem(const H2Problem& p) {
  const auto S = p.A.rows(), n = p.B.cols(), m = p.C.rows();
  const bool ok = S > 0 && p.A.cols() == S && p.B.rows() == S && n > 0 && p.C.cols() == S &&
                  m > 0 && p.Q.rows() == S && p.Q.cols() == S && p.R.rows() == n &&
                  p.R.cols() == n && p.W.rows() == S && p.W.cols() == S && p.mask.rows() == n &&
                  p.mask.cols() == m;
  if (!ok)
    throw ConfigError("structured H2: inconsistent sizes (A " + dims(p.A) + ", B " + dims(p.B) +
                      ", C " + dims(p.C) + ", Q " + dims(p.Q) + ", R " + dims(p.R) + ", W " +
                      dims(p.W) + ", mask " + dims(p.mask) + ")");
  if (!p.A.allFinite() || !p.B.allFinite() || !p.C.allFinite() || !p.Q.allFinite() ||
      !p.R.allFinite() || !p.W.allFinite())
    throw ConfigError("structured H2: a model or weight matrix has a NaN/inf entry");
  if (!(p.delta > 0.0 && p.delta <= 1.0)) {
    std::ostringstream os;
    os << "structured H2: delta must be in (0, 1], got " << p.delta;
    throw ConfigError(os.str());
  }
}

void check_gain(const H2Problem& p, const Eigen::MatrixXd& K) {
  if (K.rows() != p.B.cols() || K.cols() != p.C.rows() || !K.allFinite())
    throw ConfigError("structured H2: the gain must be finite and " + std::to_string(p.B.cols()) +
                      "x" + std::to_string(p.C.rows()) + ", got " + dims(K));
}

/// J = tr(W_o P) and ∇J = 2 (R K C − Bᵀ L A_cl) P Cᵀ (masked) from the two Gramians of A_cl.
void from_gramians(const H2Problem& p, const Eigen::MatrixXd& KC, const Eigen::MatrixXd& Acl,
                   const Eigen::MatrixXd& Wo, const LyapunovPair& g, H2Evaluation& out) {
  out.cost = (Wo * g.P).trace();
  out.spectral_radius = g.spectral_radius;
  out.lyapunov_residual = std::max(g.residual_P, g.residual_L);
  out.gradient =
      (2.0 * (p.R * KC - p.B.transpose() * g.L * Acl) * g.P * p.C.transpose()).cwiseProduct(p.mask);
}

}  // namespace

std::string to_string(H2Stop stop) {
  switch (stop) {
    case H2Stop::kGradient:
      return "relative gradient";
    case H2Stop::kMaxIterations:
      return "max iterations";
    case H2Stop::kNoProgress:
      return "no progress";
    case H2Stop::kTimeLimit:
      return "time limit";
    case H2Stop::kRadiusReached:
      return "radius reached";
    case H2Stop::kStalled:
      return "stalled";
  }
  return "?";
}

H2Evaluation evaluate_h2(const H2Problem& p, const Eigen::MatrixXd& K, bool with_gradient) {
  check_problem(p);
  check_gain(p, K);
  const Eigen::MatrixXd KC = K * p.C;
  const Eigen::MatrixXd Acl = p.A - p.B * KC;
  const Eigen::MatrixXd Wo = p.Q + KC.transpose() * p.R * KC;
  H2Evaluation out;
  if (!with_gradient) {
    const LyapunovSolution s = solve_closed_loop_covariance(Acl, p.W);
    out.cost = (Wo * s.X).trace();
    out.spectral_radius = s.spectral_radius;
    out.lyapunov_residual = s.relative_residual;
    return out;
  }
  from_gramians(p, KC, Acl, Wo, solve_closed_loop_gramians(Acl, p.W, Wo), out);
  return out;
}

namespace {

/// The optimization in scaled units: θ = the free entries of K̂ = K diag(σ), cost / J0.
class ScaledProblem {
 public:
  ScaledProblem(const H2Problem& p, const Eigen::VectorXd& sigma, double j0)
      : p_(p), sigma_(sigma), j0_(j0) {
    for (Eigen::Index j = 0; j < p.mask.cols(); ++j)
      for (Eigen::Index i = 0; i < p.mask.rows(); ++i)
        if (p.mask(i, j) != 0.0) free_.push_back({i, j});
  }
  Eigen::Index size() const { return static_cast<Eigen::Index>(free_.size()); }
  Eigen::VectorXd theta(const Eigen::MatrixXd& K) const {
    Eigen::VectorXd t(size());
    for (Eigen::Index k = 0; k < size(); ++k) {
      const auto [i, j] = free_[static_cast<std::size_t>(k)];
      t(k) = K(i, j) * sigma_(j);
    }
    return t;
  }
  Eigen::MatrixXd gain(const Eigen::VectorXd& t) const {
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(p_.mask.rows(), p_.mask.cols());
    for (Eigen::Index k = 0; k < size(); ++k) {
      const auto [i, j] = free_[static_cast<std::size_t>(k)];
      K(i, j) = t(k) / sigma_(j);
    }
    return K;
  }
  /// ∂(J/J0)/∂θ from ∇_K J.
  Eigen::VectorXd scaled_gradient(const Eigen::MatrixXd& G) const {
    Eigen::VectorXd g(size());
    for (Eigen::Index k = 0; k < size(); ++k) {
      const auto [i, j] = free_[static_cast<std::size_t>(k)];
      g(k) = G(i, j) / sigma_(j) / j0_;
    }
    return g;
  }
  double j0() const { return j0_; }
  /// The Gauss-Newton part of the Hessian in θ: ∇J = 2 ((R + BᵀLB) K C P Cᵀ − Bᵀ L A P Cᵀ) is
  /// linear in K at fixed Gramians, with ∂²J/∂K_ij∂K_kl ≈ 2 (R + BᵀLB)_ik (C P Cᵀ)_lj (the
  /// Anderson-Moore metric; symmetric positive definite for R > 0, C P Cᵀ > 0).
  Eigen::MatrixXd gauss_newton(const Eigen::MatrixXd& L, const Eigen::MatrixXd& P) const {
    const Eigen::MatrixXd RB = p_.R + p_.B.transpose() * L * p_.B;
    const Eigen::MatrixXd Y = p_.C * P * p_.C.transpose();
    const Eigen::Index n = size();
    Eigen::MatrixXd M(n, n);
    for (Eigen::Index a = 0; a < n; ++a) {
      const auto [i, j] = free_[static_cast<std::size_t>(a)];
      for (Eigen::Index b = 0; b < n; ++b) {
        const auto [k, l] = free_[static_cast<std::size_t>(b)];
        M(a, b) = 2.0 * RB(i, k) * Y(l, j) / (sigma_(j) * sigma_(l) * j0_);
      }
    }
    return 0.5 * (M + M.transpose());
  }

 private:
  const H2Problem& p_;
  Eigen::VectorXd sigma_;
  double j0_;
  std::vector<std::pair<Eigen::Index, Eigen::Index>> free_;
};

/// J/J0 and its θ-gradient at θ, or nullopt-like (ok = false) when the closed loop is not
/// strictly inside the δ-disc.
struct Point {
  bool ok = false;
  Eigen::VectorXd theta;
  double f = std::numeric_limits<double>::infinity();
  Eigen::VectorXd g;
  double rho = 0.0;
  Eigen::MatrixXd K;
};

Point evaluate_point(const H2Problem& p, const ScaledProblem& sp, const Eigen::VectorXd& theta) {
  Point pt;
  pt.theta = theta;
  pt.K = sp.gain(theta);
  // One Schur form of A_cl for the radius and both Gramians: a trial outside the disc is
  // refused before any Lyapunov solve. As evaluate_h2(), without its separate checks.
  const Eigen::MatrixXd KC = pt.K * p.C;
  const Eigen::MatrixXd Acl = p.A - p.B * KC;
  const Eigen::MatrixXd Wo = p.Q + KC.transpose() * p.R * KC;
  const LyapunovPair g = closed_loop_gramians_within(Acl, p.W, Wo, p.delta);
  pt.rho = g.spectral_radius;
  if (!(pt.rho < p.delta)) return pt;
  H2Evaluation e;
  from_gramians(p, KC, Acl, Wo, g, e);
  pt.f = e.cost / sp.j0();
  pt.g = sp.scaled_gradient(e.gradient);
  pt.ok = std::isfinite(pt.f) && pt.g.allFinite();
  return pt;
}

double relative_gradient(const Point& pt) {
  return pt.g.norm() * std::max(pt.theta.norm(), 1e-300) / pt.f;
}

/// The stds of the measurements y = C s at K0: σ_j = sqrt((C P0 Cᵀ)_jj) (1 where it is 0).
Eigen::VectorXd measurement_scaling(const H2Problem& p, const Eigen::MatrixXd& K0) {
  const LyapunovSolution s = solve_closed_loop_covariance(p.A - p.B * K0 * p.C, p.W);
  Eigen::VectorXd sigma = (p.C * s.X * p.C.transpose()).diagonal().cwiseMax(0.0).cwiseSqrt();
  const double top = sigma.maxCoeff();
  for (Eigen::Index j = 0; j < sigma.size(); ++j)
    if (!(sigma(j) > 1e-12 * top) || !std::isfinite(sigma(j))) sigma(j) = top > 0.0 ? top : 1.0;
  return sigma;
}

void check_start(const H2Problem& p, const Eigen::MatrixXd& K0, const StructuredH2Options& o) {
  check_problem(p);
  check_gain(p, K0);
  for (Eigen::Index i = 0; i < K0.rows(); ++i)
    for (Eigen::Index j = 0; j < K0.cols(); ++j)
      if (p.mask(i, j) == 0.0 && K0(i, j) != 0.0)
        throw ConfigError("structured H2: the start gain has K(" + std::to_string(i) + ", " +
                          std::to_string(j) + ") != 0 off the structure");
  if (!(o.gradient_tol > 0.0) || o.max_iterations < 0 || !(o.time_limit_s > 0.0) ||
      !(o.armijo_c > 0.0 && o.armijo_c < 0.5) || !(o.wolfe_c > o.armijo_c && o.wolfe_c < 1.0) ||
      o.max_backtracks < 1 || o.stall_iterations < 0 || !(o.stall_tol >= 0.0) ||
      !(o.cost_noise >= 0.0 && o.cost_noise < 1e-3))
    throw ConfigError(
        "structured H2: need gradient_tol > 0, max_iterations >= 0, time_limit_s > 0, "
        "armijo_c in (0, 0.5), wolfe_c in (armijo_c, 1), max_backtracks >= 1, "
        "stall_iterations >= 0, stall_tol >= 0, cost_noise in [0, 1e-3)");
}

}  // namespace

namespace {

/// φ(t) = f(θ + t d) along one search direction, with φ'(t) = ∇f(θ + t d)ᵀ d.
struct LineSearch {
  const H2Problem& p;
  const ScaledProblem& sp;
  const StructuredH2Options& o;
  StructuredH2Result& res;
  const Point& x;
  const Eigen::VectorXd& d;
  double slope0;  ///< φ'(0) < 0
  double noise;   ///< |f| rounding band: a change of f within it is not a measurable change

  Point at(double t) const {
    Point pt = evaluate_point(p, sp, x.theta + t * d);
    ++res.evaluations;
    if (!pt.ok) ++res.rejected_outside_disc;
    return pt;
  }
  double slope(const Point& pt) const { return pt.g.dot(d); }
  /// Sufficient decrease (Armijo), or, within the rounding band of f, no measurable increase
  /// (Hager and Zhang's approximate Wolfe condition, with its slope bound in curvature()).
  bool decrease(const Point& pt, double t) const {
    return pt.f <= x.f + o.armijo_c * t * slope0 || pt.f <= x.f + noise;
  }
  bool curvature(const Point& pt, double t) const {
    const double s = slope(pt);
    if (pt.f <= x.f + o.armijo_c * t * slope0) return std::abs(s) <= -o.wolfe_c * slope0;
    // approximate Wolfe: f flat to rounding, the slope has turned by the Wolfe factor (Hager,
    // Zhang 2005: reaches the minimizer to the gradient's accuracy, not f's square root).
    return s >= o.wolfe_c * slope0 && s <= (1.0 - 2.0 * o.armijo_c) * -slope0;
  }
};

/// A step satisfying the strong Wolfe conditions (or their approximate form near the rounding
/// floor of f) by bracketing and safeguarded cubic interpolation (Nocedal, Wright, Alg. 3.5/3.6);
/// a trial outside the δ-disc shortens the step. Returns false when no step decreases f; `best`
/// is then an Armijo point if one was seen (accepted without the curvature condition).
bool wolfe_step(const LineSearch& ls, double t, Point& out, double& t_out) {
  const StructuredH2Options& o = ls.o;
  double lo = 0.0, f_lo = ls.x.f, s_lo = ls.slope0;
  double hi = -1.0, f_hi = 0.0, s_hi = 0.0;  // hi < 0: no upper bracket yet
  bool hi_ok = false;
  Point lo_pt;
  bool have_lo = false;
  const double theta_norm = std::max(ls.x.theta.norm(), 1.0), d_norm = ls.d.norm();
  for (int k = 0; k < o.max_backtracks; ++k) {
    if (!(t * d_norm > 1e-15 * theta_norm)) break;  // the step is below the arithmetic
    Point pt = ls.at(t);
    if (!pt.ok) {  // outside the disc: shorten, toward the last good point
      hi = t;
      hi_ok = false;
      t = lo + 0.5 * (t - lo);
      continue;
    }
    const double s = ls.slope(pt);
    if (!ls.decrease(pt, t) || (pt.f >= f_lo + ls.noise && have_lo)) {
      hi = t;
      f_hi = pt.f;
      s_hi = s;
      hi_ok = true;
    } else {
      if (ls.curvature(pt, t)) {
        out = std::move(pt);
        t_out = t;
        return true;
      }
      if (s * ((hi < 0.0 ? t + 1.0 : hi) - lo) >= 0.0 && hi >= 0.0) {
        hi = lo;
        f_hi = f_lo;
        s_hi = s_lo;
        hi_ok = true;
      } else if (s >= 0.0 && hi < 0.0) {
        hi = lo;
        f_hi = f_lo;
        s_hi = s_lo;
        hi_ok = true;
      }
      lo = t;
      f_lo = pt.f;
      s_lo = s;
      lo_pt = std::move(pt);
      have_lo = true;
    }
    if (hi < 0.0) {  // no bracket yet: extrapolate
      t = 4.0 * t;
      continue;
    }
    // Next trial in [lo, hi]: the cubic's minimizer when both ends are evaluated, safeguarded to
    // the interval's inner 80 %; bisection otherwise.
    const double a = std::min(lo, hi), b = std::max(lo, hi), w = b - a;
    double next = 0.5 * (lo + hi);
    if (hi_ok) {
      const double d1 = s_lo + s_hi - 3.0 * (f_lo - f_hi) / (lo - hi);
      const double disc = d1 * d1 - s_lo * s_hi;
      if (disc >= 0.0) {
        const double d2 = std::copysign(std::sqrt(disc), hi - lo);
        const double c = hi - (hi - lo) * (s_hi + d2 - d1) / (s_hi - s_lo + 2.0 * d2);
        if (std::isfinite(c)) next = c;
      }
    }
    t = std::clamp(next, a + 0.1 * w, b - 0.1 * w);
  }
  if (have_lo && lo_pt.f < ls.x.f) {
    out = std::move(lo_pt);
    t_out = lo;
    return true;
  }
  return false;
}

}  // namespace

StructuredH2Result minimize_structured_h2(const H2Problem& p, const Eigen::MatrixXd& K0,
                                          const StructuredH2Options& o) {
  check_start(p, K0, o);
  const auto t0 = Clock::now();
  const H2Evaluation e0 = [&] {
    const double rho = [&] {
      Eigen::EigenSolver<Eigen::MatrixXd> es(p.A - p.B * K0 * p.C, false);
      return es.eigenvalues().cwiseAbs().maxCoeff();
    }();
    if (!(rho < p.delta)) {
      std::ostringstream os;
      os << "structured H2: the start gain's closed loop has spectral radius " << rho
         << ", not inside the disc of radius delta = " << p.delta;
      throw ConfigError(os.str());
    }
    return evaluate_h2(p, K0, false);
  }();
  const ScaledProblem sp(p, measurement_scaling(p, K0), e0.cost);
  StructuredH2Result res;
  res.start_cost = e0.cost;
  Point x = evaluate_point(p, sp, sp.theta(K0));
  res.evaluations = 1;
  const Eigen::Index dim = sp.size();
  // The inverse Hessian approximation, from the inverse of the Gauss-Newton (Anderson-Moore)
  // metric at the start where that is positive definite (it captures the gains' very different
  // scales and each joint's coupling through P), else the identity (scaled after the first step).
  Eigen::MatrixXd H = Eigen::MatrixXd::Identity(dim, dim);
  bool scaled_h = false;
  const auto metric_start = [&] {
    if (!o.gauss_newton_start) return false;
    const Eigen::MatrixXd KC = x.K * p.C;
    const LyapunovPair g =
        solve_closed_loop_gramians(p.A - p.B * KC, p.W, p.Q + KC.transpose() * p.R * KC);
    Eigen::LLT<Eigen::MatrixXd> llt(sp.gauss_newton(g.L, g.P));
    if (llt.info() != Eigen::Success) return false;
    H = llt.solve(Eigen::MatrixXd::Identity(dim, dim));
    H = 0.5 * (H + H.transpose());
    return H.allFinite();
  };
  scaled_h = metric_start();
  if (!scaled_h) H.setIdentity();
  res.stop = H2Stop::kMaxIterations;
  // The stall watch: the cost and the best relative gradient `stall_iterations` iterations ago.
  std::vector<double> f_hist, rg_hist;
  double best_rg = std::numeric_limits<double>::infinity();
  for (int it = 0;; ++it) {
    res.relative_gradient = relative_gradient(x);
    best_rg = std::min(best_rg, res.relative_gradient);
    if (res.relative_gradient <= o.gradient_tol) {
      res.stop = H2Stop::kGradient;
      break;
    }
    f_hist.push_back(x.f);
    rg_hist.push_back(best_rg);
    if (o.stall_iterations > 0 && it >= o.stall_iterations) {
      const std::size_t back = f_hist.size() - 1 - static_cast<std::size_t>(o.stall_iterations);
      const double decrease = (f_hist[back] - x.f) / x.f;
      // Neither the cost (beyond its rounding) nor the gradient (by 10 %) improved.
      if (decrease <= o.stall_tol && best_rg > 0.9 * rg_hist[back]) {
        res.stop = H2Stop::kStalled;
        break;
      }
    }
    if (it >= o.max_iterations) break;
    if (std::chrono::duration<double>(Clock::now() - t0).count() > o.time_limit_s) {
      res.stop = H2Stop::kTimeLimit;
      break;
    }
    Eigen::VectorXd d = -H * x.g;
    double slope = x.g.dot(d);
    if (!(slope < 0.0)) {  // not a descent direction: restart from steepest descent
      H.setIdentity();
      scaled_h = false;
      d = -x.g;
      slope = -x.g.squaredNorm();
    }
    // First step (or after a restart): a step of 1% of the scaled gains.
    const double t_init =
        scaled_h ? 1.0 : std::min(1.0, 0.01 * std::max(x.theta.norm(), 1.0) / d.norm());
    const int evals_before = res.evaluations;
    const LineSearch ls{p, sp, o, res, x, d, slope, o.cost_noise * std::abs(x.f)};
    Point trial;
    double t = 0.0;
    if (!wolfe_step(ls, t_init, trial, t)) {
      if (scaled_h) {  // retry once from steepest descent before giving up
        H.setIdentity();
        scaled_h = false;
        continue;
      }
      res.stop = H2Stop::kNoProgress;
      break;
    }
    const Eigen::VectorXd s = trial.theta - x.theta;
    const Eigen::VectorXd y = trial.g - x.g;
    const double sy = s.dot(y);
    const bool updated = sy > 1e-12 * s.norm() * y.norm();
    if (updated) {
      if (!scaled_h) {
        H *= sy / y.squaredNorm();
        scaled_h = true;
      }
      const double r = 1.0 / sy;
      const Eigen::VectorXd Hy = H * y;
      H += (r * r * y.dot(Hy) + r) * s * s.transpose() -
           r * (Hy * s.transpose() + s * Hy.transpose());
    }
    x = std::move(trial);
    res.iterations = it + 1;
    if (o.on_iteration) {
      H2IterationInfo info;
      info.iteration = res.iterations;
      info.cost_ratio = x.f;
      info.relative_gradient = relative_gradient(x);
      info.step = t;
      info.evaluations = res.evaluations;
      info.trials = res.evaluations - evals_before;
      info.rejected_outside_disc = res.rejected_outside_disc;
      info.curvature_update = updated;
      info.spectral_radius = x.rho;
      info.elapsed_s = std::chrono::duration<double>(Clock::now() - t0).count();
      o.on_iteration(info);
    }
    if (x.rho < o.stop_below_radius) {
      res.stop = H2Stop::kRadiusReached;
      break;
    }
  }
  if (x.f > 1.0) {  // never worse than the start (approximate-Wolfe steps within f's rounding)
    x = evaluate_point(p, sp, sp.theta(K0));
  }
  res.K = x.K;
  res.cost = x.f * sp.j0();
  res.spectral_radius = x.rho;
  res.solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return res;
}

Eigen::MatrixXd stabilize_structured(const H2Problem& p, Eigen::MatrixXd K,
                                     const StructuredH2Options& o, int& stages, int& iterations,
                                     int max_stages) {
  check_problem(p);
  check_gain(p, K);
  if (!(o.stabilize_time_limit_s > 0.0))
    throw ConfigError("structured H2: stabilize_time_limit_s must be > 0");
  const auto t0 = Clock::now();
  const auto elapsed_s = [&] { return std::chrono::duration<double>(Clock::now() - t0).count(); };
  stages = 0;
  iterations = 0;
  const auto radius = [&](const Eigen::MatrixXd& G) {
    Eigen::EigenSolver<Eigen::MatrixXd> es(p.A - p.B * G * p.C, false);
    return es.eigenvalues().cwiseAbs().maxCoeff();
  };
  double rho = radius(K);
  const double start_rho = rho;
  bool stalled = false;
  while (!(rho < p.delta)) {
    const double left_s = o.stabilize_time_limit_s - elapsed_s();
    if (stalled || stages >= max_stages || !std::isfinite(rho) || !(left_s > 0.0)) {
      std::ostringstream os;
      os << "structured H2: no decentralized gain inside the delta-disc found: " << stages
         << " continuation stage(s) took the spectral radius from " << start_rho << " to " << rho
         << " >= delta = " << p.delta << " and stopped: "
         << (stalled           ? "no progress in the last stage"
             : !(left_s > 0.0) ? "the stabilization's time limit of " +
                                     std::to_string(o.stabilize_time_limit_s) + " s"
             : stages >= max_stages ? std::to_string(max_stages) + " stages"
                                    : "the radius is not finite");
      throw InfeasibleError(os.str());
    }
    const double gamma = 1.001 * rho;
    H2Problem scaled = p;
    scaled.A /= gamma;
    scaled.B /= gamma;
    scaled.delta = 1.0;
    StructuredH2Options so = o;
    so.stop_below_radius = p.delta / gamma;
    so.time_limit_s = std::min(o.time_limit_s, left_s);
    const StructuredH2Result r = minimize_structured_h2(scaled, K, so);
    ++stages;
    iterations += r.iterations;
    const double next = radius(r.K);
    if (!(next < rho * (1.0 - 1e-9)) && r.stop != H2Stop::kRadiusReached) {
      stalled = true;  // keep the best gain and its radius for the message
      continue;
    }
    K = r.K;
    rho = next;
  }
  return K;
}

}  // namespace jointnet::designer
