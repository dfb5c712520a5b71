#pragma once
/// The plant node: the DDS shell around a PlantStepper (the body of jointnet-plant; the CLI can
/// run it too). Not real-time safe to construct; run_plant() is the node.
#include <cstdint>
#include <optional>
#include <string>

#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/realtime.hpp"
#include "jointnet/dds/shutdown.hpp"

namespace jointnet::runtime {

enum class PlantMode { kLockstep, kRealtime };

struct PlantNodeOptions {
  std::string robot;  ///< robot YAML
  PlantMode mode = PlantMode::kLockstep;
  double duration_s = 2.0;    ///< run length (s); ticks = round(duration / T)
  std::optional<int> domain;  ///< else $JOINTNET_DOMAIN, else 0
  std::string qos_file;       ///< else find_qos_file()
  std::string profile = dds::kDefaultParticipantProfile;
  bool ideal_sensors = false;
  std::string trace;                 ///< CSV output (empty: none)
  int lockstep_timeout_ms = 2000;    ///< lockstep: max wait for the n commands of one tick
  int no_command_timeout_ms = 100;   ///< realtime: no command at all for this long -> hold 0 V
  int discovery_timeout_ms = 20000;  ///< wait for n agents (state readers and command writers)
  bool require_gains = false;        ///< also wait until every agent reports active gains
  bool quiet = false;
  /// --impair: delay/jitter/loss injected into the plant's readers (command and status topics)
  /// that the spec selects (jointnet/dds/impairment.hpp); off by default.
  dds::ImpairmentSpec impairment;
  /// SCHED_FIFO / affinity / mlockall, applied by run_plant before any DDS thread exists; the
  /// outcome is logged and reported in the JSON summary ("realtime"), a refusal is not an error.
  dds::RealtimeOptions realtime;
};

/// Exit codes of run_plant.
inline constexpr int kExitOk = 0;
inline constexpr int kExitDiscovery = 2;        ///< agents not matched within the timeout
inline constexpr int kExitLockstepTimeout = 3;  ///< a tick's commands did not all arrive
inline constexpr int kExitSolver = 4;           ///< CVODE failed
inline constexpr int kExitInterrupted = 130;    ///< SIGINT/SIGTERM before the end of the run

/// Runs the plant node until the run ends or a signal arrives. Returns the exit code. Throws
/// std::exception on startup errors (bad robot file, QoS file, participant).
int run_plant(const PlantNodeOptions& options, dds::Notifier& wake,
              const dds::ShutdownSignal& shutdown);

}  // namespace jointnet::runtime
