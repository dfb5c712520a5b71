#pragma once
/// The plant node: the DDS shell of jointnet-plant. It wires the per-joint state writers and
/// command/status readers to the TickScheduler (what to apply when, the drive watchdog:
/// tick_scheduler.hpp), the PlantStepper / SampleIntegrator (the physics), the trace
/// (trace_recorder.hpp) and the PlantStatus (status_mailbox.hpp, status_publisher.hpp), and prints
/// plant_summary()'s JSON.
/// Not real-time safe to construct; run_plant() is the node.
#include <cstdint>
#include <string>
#include <vector>

#include "jointnet/dds/participant.hpp"
#include "jointnet/error.hpp"
#include "jointnet/node/options.hpp"
#include "jointnet/node/shutdown.hpp"
#include "jointnet/plant/simulator.hpp"
#include "tick_scheduler.hpp"

namespace jointnet::plant {

struct PlantNodeOptions {
  std::string robot;  ///< robot YAML
  PlantMode mode = PlantMode::kLockstep;
  double duration_s = 2.0;  ///< run length (s); ticks = round(duration / T)
  /// Lockstep: one session per entry (s each) instead of one run of duration_s, all in this
  /// process on one participant: phase p (1-based) starts from the home equilibrium with a new
  /// session id once every agent reports reference version p, and prints its own summary line;
  /// the trace path's "{phase}" becomes p (check_phases).
  std::vector<double> phase_durations_s;
  node::NodeOptions node;  ///< domain, QoS, impairment (on the command and status readers),
                           ///< real-time settings (applied by run_plant before any DDS thread
                           ///< exists; reported in the JSON summary, a refusal is not an
                           ///< error), --quiet
  bool ideal_sensors = false;
  Integrator integrator = Integrator::kCvode;  ///< the plant's SUNDIALS integrator (--integrator)
  std::string trace;                           ///< CSV output (empty: none)
  int lockstep_timeout_ms = 2000;    ///< lockstep: max wait for the n commands of one tick
  int watchdog_ms = 20;              ///< realtime: a joint without commands this long goes safe
  SafeLawSpec safe_law;              ///< what a safe drive applies (0 V or damping only)
  int status_period_ms = 100;        ///< PlantStatus period (also on change); 0: no PlantStatus
  int discovery_timeout_ms = 20000;  ///< wait for n agents (state readers and command writers)
  bool require_gains = false;        ///< also wait until every agent reports active gains
};

/// Exit codes of run_plant (jointnet/error.hpp).
inline constexpr int kExitOk = to_int(ExitCode::kOk);
inline constexpr int kExitDiscovery = to_int(ExitCode::kNotDiscovered);  ///< agents not matched
inline constexpr int kExitLockstepTimeout = to_int(ExitCode::kLockstepTimeout);
inline constexpr int kExitSolver = to_int(ExitCode::kSolverFailed);      ///< CVODE failed
inline constexpr int kExitInterrupted = to_int(ExitCode::kInterrupted);  ///< SIGINT/SIGTERM

/// Runs the plant node until the run ends or a signal arrives. Returns the exit code. Throws
/// jointnet::ConfigError on a bad robot file or duration, std::exception on other startup errors
/// (QoS file, participant).
int run_plant(const PlantNodeOptions& options, dds::Notifier& wake,
              const node::ShutdownSignal& shutdown);

}  // namespace jointnet::plant
