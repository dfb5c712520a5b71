#pragma once

#include <Eigen/Core>
#include <complex>
#include <random>
#include <vector>

#include "jointnet/plant/robot_model.hpp"

namespace jointnet::plant {

/// A digital Butterworth differentiator: H(s) = s · B_N(s/Ω_c), B_N the N-th order Butterworth
/// low-pass, mapped to z by the bilinear transform with the cut-off pre-warped, so that its gain
/// at the cut-off is exactly that of the analog filter, −3.01 dB below the ideal differentiator.
/// This is the paper's velocity estimator (3rd order, 20 Hz, 1 kHz). Direct form II transposed.
class ButterworthDifferentiator {
 public:
  /// order 1..8, 0 < cutoff_hz < Nyquist; throws ConfigError otherwise.
  ButterworthDifferentiator(int order, double cutoff_hz, double period_s);

  /// Sets the internal state to the steady state of a constant input x0 (output 0).
  void reset(double x0) noexcept;
  /// One sample: input position, output velocity estimate. Allocates nothing.
  double step(double x) noexcept;
  /// Frequency response at f (Hz), H(e^{jωT}).
  std::complex<double> response(double f_hz) const;

  const std::vector<double>& b() const { return b_; }  ///< numerator, b_0..b_N
  const std::vector<double>& a() const { return a_; }  ///< denominator, a_0 = 1..a_N

 private:
  std::vector<double> b_, a_, z_;
  double period_s_;
};

/// Rounds an angle to the nearest multiple of the encoder's step (2π / counts).
inline double quantize(double angle_rad, double step_rad) noexcept {
  return step_rad > 0.0 ? std::round(angle_rad / step_rad) * step_rad : angle_rad;
}

/// Which sensor models are on. Each can be switched to ideal.
struct SensorSwitches {
  bool ideal_link_encoder = false;
  bool ideal_motor_encoder = false;
  bool ideal_velocity = false;  ///< true: velocities are the true ones
  bool noise = true;            ///< apply position noise if the model's std > 0
  /// All sensors ideal: the measured state equals the true one.
  static SensorSwitches all_ideal() { return {true, true, true, false}; }
};

/// The plant's sensors (paper section IV-A): 12-bit link encoder; 12-bit motor encoder before the
/// 100:1 gearbox (step 2π/(4096·N) on the link side); velocities from a Butterworth
/// differentiator of the measured positions; optional seeded white noise on positions.
class SensorModel {
 public:
  /// Switches are combined with the model's own `ideal` flags (either makes a sensor ideal).
  explicit SensorModel(const RobotModel& model, const SensorSwitches& switches = {});

  /// Restarts the filters at the true state x (4n) as if it had been held forever.
  void reset(const Eigen::VectorXd& x_true);
  /// Measures the true state x (4n) into measured (4n, same order). Allocates nothing.
  void measure(const Eigen::VectorXd& x_true, Eigen::VectorXd& measured) noexcept;

  double link_step_rad() const { return link_step_; }
  double motor_step_rad(int joint) const { return motor_step_[static_cast<std::size_t>(joint)]; }

 private:
  double position(double x, double step, bool ideal) noexcept;

  int n_;
  double link_step_ = 0.0;
  std::vector<double> motor_step_;
  bool ideal_link_, ideal_motor_, ideal_velocity_;
  double noise_std_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::vector<ButterworthDifferentiator> link_filters_, motor_filters_;
};

}  // namespace jointnet::plant
