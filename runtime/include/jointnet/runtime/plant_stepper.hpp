#pragma once
/// The plant half of the closed loop, shared by the in-process loop and the jointnet-plant node so
/// that both run the very same calls: per tick, measure() once, then advance() over the sample
/// (once with u held, or in pieces when commands arrive inside the sample in realtime mode).

#include <Eigen/Core>

#include "jointnet/plant/robot_model.hpp"
#include "jointnet/plant/sensors.hpp"
#include "jointnet/plant/simulator.hpp"

namespace jointnet::runtime {

struct PlantOptions {
  bool ideal_sensors = false;            ///< all sensor models off (measured = true state)
  plant::SimulatorOptions simulator{};   ///< CVODE options
  Eigen::VectorXd initial_state;         ///< 4n [q; qd; θ; θd]; empty: the home equilibrium
};

/// CVODE simulator + sensor model of one robot. Not copyable; keeps a reference to `model`.
class PlantStepper {
 public:
  /// Throws plant::ConfigError on a wrong initial state size or non-finite entries, and
  /// plant::SolverError if CVODE cannot be set up.
  PlantStepper(const plant::RobotModel& model, const PlantOptions& options);

  /// Measures the current true state with the sensor model (call exactly once per tick: the
  /// velocity filters are stateful). Returns the measured 4n vector. Allocates nothing.
  const Eigen::VectorXd& measure() noexcept;
  /// Integrates duration_s (> 0) with u (n, V) held. Allocates nothing; never throws.
  plant::SimStatus advance(const Eigen::VectorXd& u, double duration_s) noexcept;

  const Eigen::VectorXd& state() const { return sim_.state(); }
  const Eigen::VectorXd& measured() const { return measured_; }
  double time() const { return sim_.time(); }
  int num_joints() const { return n_; }
  double period_s() const { return period_s_; }
  const plant::Simulator& simulator() const { return sim_; }

 private:
  int n_;
  double period_s_;
  plant::Simulator sim_;
  plant::SensorModel sensors_;
  Eigen::VectorXd measured_;
};

/// The initial state: options.initial_state if set (validated), else the home equilibrium.
Eigen::VectorXd initial_state_for(const plant::RobotModel& model, const PlantOptions& options);

}  // namespace jointnet::runtime
