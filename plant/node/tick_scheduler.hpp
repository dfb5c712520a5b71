#pragma once
/// The plant's tick scheduler: what jointnet-plant does with each joint command and when a tick
/// ends, in lockstep and in realtime, and the per-tick statistics of a run. Transport-free: it
/// takes commands (the value type dds::CommandSample) with their receive times and the tick's
/// times as arguments (CLOCK_MONOTONIC ns), reads no clock and owns no DDS entity; the node shell
/// (plant_node.cpp) wires it to the readers, the PlantStepper/SampleIntegrator and the writers,
/// and the unit tests drive it with a fake transport and a fake clock.
///
/// One tick, both modes: begin_tick(now) → on_command(...) for every command taken, poll(now)
/// between them until it is not kWaiting → close_sample(now) → (the physics) → complete_tick(now).
///
/// - lockstep: tick k waits until the n commands of tick k have arrived (kComplete: advance T with
///   them held) or, if `lockstep_timeout_ns` after the tick's start some are still missing,
///   kTimeout (missing_joints() names them; the run ends).
/// - realtime: tick k starts at the absolute time tick_start_ns(k) = start + k T. A command takes
///   effect at its arrival offset inside the sample; a late one (of an earlier tick, newer than
///   the last one applied for its joint) still takes effect when it arrives and is counted; the
///   sample ends when all n of tick k arrived or at its end (kSampleOver). A joint without its
///   command of tick k in sample k counts as missed.
///
/// The drives (issue 12): each joint's drive (it stands for the joint's motor driver) applies a
/// voltage, applied_u(), from the start on: `initial_u` (the plant's holding voltage at home)
/// until the joint's first command, then its commands. Realtime, update_drives() at each tick's
/// start is the drive watchdog: a joint with no command computed with gains for `watchdog_ns`
/// (of wall time, or of the plant's own time: watchdog_ns / T ticks since the tick in which the
/// last one arrived, so the ticks a plant catches up in a burst after a freeze are judged as the
/// drive would live them; a command's own tick does not matter, so a steadily delayed loop is
/// not a silent one) goes to its safe law (0 V, or damping only: u
/// = −KDM θ̇ within ±V_max, from the measured motor velocity of the tick), says so (drive(), the
/// counters, a DriveEvent) and leaves it only when a command of that joint computed with gains is
/// applied again. A command without gains (kCommandNoGains) is applied while the drive is ok but
/// does not feed the watchdog; while the drive is safe it is counted (kSafeHeld) and not applied. A
/// command whose u is not finite or beyond ±max_abs_u_v is refused (kBadValue). Lockstep has no
/// watchdog (the tick waits for every command).
///
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "jointnet/dds/samples.hpp"

namespace jointnet::plant {

enum class PlantMode : std::uint8_t { kLockstep, kRealtime };

/// "lockstep" or "realtime".
constexpr const char* to_string(PlantMode mode) noexcept {
  return mode == PlantMode::kRealtime ? "realtime" : "lockstep";
}

/// The safe law of a drive whose joint lost its controller.
enum class SafeLaw : std::uint8_t {
  kZero,    ///< 0 V
  kDamping  ///< u = −KDM θ̇ within ±V_max (damping only: the joint brakes, gravity still acts)
};
/// "zero" or "damping".
constexpr const char* to_string(SafeLaw law) noexcept {
  return law == SafeLaw::kDamping ? "damping" : "zero";
}

/// A safe law as the plant's --safe-law option gives it.
struct SafeLawSpec {
  SafeLaw law = SafeLaw::kZero;
  double damping_v_s_per_rad = 0.0;  ///< KDM (kDamping)
};
/// Parses "zero" or "damping:KDM" (KDM a finite number >= 0, V·s/rad). Throws ConfigError naming
/// --safe-law and the value otherwise.
SafeLawSpec parse_safe_law(const std::string& text);
/// "zero" or "damping:KDM" (the form parse_safe_law reads).
std::string describe(const SafeLawSpec& spec);

struct TickSchedulerOptions {
  PlantMode mode = PlantMode::kLockstep;
  int joints = 0;                    ///< n (> 0)
  double max_abs_u_v = 1000.0;       ///< a larger |u| no agent can have computed: refused
  std::uint64_t ticks = 0;           ///< ticks of the run (> 0); the statistics are sized for them
  std::int64_t period_ns = 1000000;  ///< T (ns, > 0)
  /// lockstep: the n commands of a tick must arrive within this of the tick's start (ns, > 0)
  std::int64_t lockstep_timeout_ns = 2000000000;
  /// realtime: a joint with no command computed with gains for this long goes to its safe law
  /// (ns, > 0)
  std::int64_t watchdog_ns = 20000000;
  SafeLaw safe_law = SafeLaw::kZero;
  double damping_v_s_per_rad = 0.0;  ///< kDamping: KDM (V·s/rad, finite, >= 0)
  /// Per joint (n values, each finite and > 0): the bound of the safe law's voltage (V). Empty:
  /// unbounded (allowed only with kZero).
  std::vector<double> voltage_limit_v;
  /// Per joint (n finite values): the voltage each drive applies before its first command (V).
  /// Empty: 0 V.
  std::vector<double> initial_u;
};

/// What the scheduler decided about one command.
enum class CommandVerdict : std::uint8_t {
  kApply,      ///< apply u to the joint (lockstep: for the whole sample; realtime: from offset_s)
  kForeign,    ///< its joint_id is not the joint of the topic it came on (or not 1..n): ignored
  kStale,      ///< lockstep: of an earlier tick; realtime: of a tick ≤ the last one applied
  kDuplicate,  ///< lockstep: a second command of the joint for the current tick
  kFuture,     ///< of a tick whose state has not been published yet
  kBadValue,   ///< its u is NaN, infinite or beyond ±max_abs_u_v: refused
  kSafeHeld    ///< realtime: computed without gains while the joint's drive is safe: not applied
};

/// A drive's state change or a sign of a lost peer, for the summary and the plant's status.
struct DriveEvent {
  enum class Kind : std::uint8_t {
    kSafe,            ///< the watchdog put the joint's drive in its safe law
    kResumed,         ///< a command with gains took the drive out of its safe law
    kDeadlineMissed,  ///< the command topic's DDS deadline passed (first miss since a command)
    kWriterLost       ///< the joint's command writer unmatched (its participant's lease expired)
  };
  Kind kind = Kind::kSafe;
  std::uint16_t joint = 0;           ///< 1..n
  std::uint64_t tick = 0;            ///< the tick in progress
  std::int64_t at_ns = 0;            ///< when it happened (CLOCK_MONOTONIC ns)
  std::int64_t last_command_ns = 0;  ///< the joint's last command before it (0: none yet)
  double u_v = 0.0;                  ///< kSafe / kResumed: the voltage applied from then on (V)
};
/// "safe", "resumed", "deadline_missed", "writer_lost".
const char* to_string(DriveEvent::Kind kind) noexcept;

/// "apply", "foreign", "stale", "duplicate", "future", "bad_value", "safe_held".
const char* to_string(CommandVerdict verdict) noexcept;

/// The scheduler's answer to one command.
struct CommandAction {
  CommandVerdict verdict = CommandVerdict::kStale;
  int joint = -1;  ///< 0-based joint index (-1 when foreign)
  double u = 0.0;  ///< kApply: the voltage to hold (V)
  /// kApply, realtime: where the command takes effect, the receive time minus the current tick's
  /// start (s); < 0 for a command that arrived before the sample began (SampleIntegrator clamps
  /// it to the offset already integrated). Lockstep: 0.
  double offset_s = 0.0;
  std::uint64_t ticks_late = 0;  ///< kApply: current tick − the command's tick (0: on time)
  bool ends_safe = false;        ///< kApply, realtime: this command took the drive out of safe

  bool apply() const noexcept { return verdict == CommandVerdict::kApply; }
};

/// Where the current tick stands (poll()).
enum class TickState : std::uint8_t {
  kWaiting,     ///< wait for more commands, at most until deadline_ns()
  kComplete,    ///< every joint's command of this tick has been applied
  kTimeout,     ///< lockstep: the timeout passed; missing_joints() are silent; the run fails
  kSampleOver,  ///< realtime: the sample's time is up; finish it with what arrived
};

/// What close_sample() found.
struct SampleEnd {
  int missed = 0;  ///< realtime: joints whose command of this tick did not arrive in it
};

/// What update_drives() changed at the tick's start.
struct DriveUpdate {
  int went_safe = 0;  ///< joints whose drive went to its safe law at this tick
  int safe = 0;       ///< joints whose drive is in its safe law at this tick
};

/// The run's counters (the plant's JSON summary).
struct TickCounters {
  std::uint64_t ticks_done = 0;      ///< ticks completed (physics integrated over the whole sample)
  std::uint64_t stale = 0;           ///< commands dropped as stale, duplicate or future (all three)
  std::uint64_t duplicates = 0;      ///< of which duplicates (lockstep)
  std::uint64_t future = 0;          ///< of which for a tick not yet published
  std::uint64_t foreign = 0;         ///< commands naming another joint than their topic's
  std::uint64_t bad_value = 0;       ///< commands refused: u not finite or beyond ±max_abs_u_v
  std::uint64_t safe_held = 0;       ///< realtime: commands without gains not applied (drive safe)
  std::uint64_t late_applied = 0;    ///< realtime: commands applied in a later tick than their own
  std::uint64_t all_safe_ticks = 0;  ///< realtime: ticks with every joint's drive in its safe law
  std::uint64_t drive_events_dropped = 0;  ///< events beyond kMaxDriveEvents (counted only)
  std::uint64_t overruns = 0;  ///< realtime: ticks that woke a whole period or more late
  std::int64_t max_start_lateness_ns = 0;  ///< realtime: worst wake-up minus ideal start (ns)
};

class TickScheduler {
 public:
  /// Drive events kept for the summary (further ones are counted in drive_events_dropped).
  static constexpr std::size_t kMaxDriveEvents = 256;
  /// Of which deadline misses at most (the rest is kept for safe, resumed and writer-lost events).
  static constexpr std::size_t kMaxDeadlineMissEvents = kMaxDriveEvents / 2;

  /// Allocates every buffer of the run. Throws jointnet::ConfigError naming the field when joints,
  /// ticks, period_ns, a timeout or the watchdog is not > 0, KDM is negative or not finite, or
  /// voltage_limit_v / initial_u do not have n valid entries (voltage_limit_v is required with
  /// the damping law).
  explicit TickScheduler(const TickSchedulerOptions& options);

  const TickSchedulerOptions& options() const noexcept { return o_; }
  PlantMode mode() const noexcept { return o_.mode; }
  int joints() const noexcept { return o_.joints; }

  /// Realtime: fixes the absolute schedule, tick 0 at `now_ns` + 2 T (room for the first wake-up);
  /// every joint's watchdog starts there too. Lockstep: nothing to do.
  void start(std::int64_t now_ns) noexcept;
  /// The ideal start of tick k, start + k T (ns; realtime, after start()).
  std::int64_t tick_start_ns(std::uint64_t k) const noexcept;

  /// The tick begin_tick() begins next (= ticks done).
  std::uint64_t next_tick() const noexcept { return c_.ticks_done; }
  /// True once every planned tick is complete.
  bool done() const noexcept { return c_.ticks_done >= o_.ticks; }

  /// Begins tick next_tick() at `now_ns`: lockstep, the tick's start (the timeout counts from
  /// it); realtime, when the thread woke for it (its lateness against tick_start_ns(k) is
  /// recorded, an overrun if ≥ T). Returns the tick k.
  std::uint64_t begin_tick(std::int64_t now_ns) noexcept;
  /// The tick in progress (the last one begun).
  std::uint64_t tick() const noexcept { return k_; }

  /// Realtime, at the start of the current tick (`now_ns`, after begin_tick and the measurement,
  /// before the states are published): the drive watchdog. A joint whose last command computed
  /// with gains arrived more than watchdog_ns before `now_ns`, or more than watchdog_ns / T
  /// ticks before the current one, goes safe; every safe joint's
  /// applied_u() is its safe law of `thetad` (n measured motor velocities, rad/s). Lockstep:
  /// nothing changes.
  DriveUpdate update_drives(std::int64_t now_ns, std::span<const double> thetad) noexcept;

  /// Decides about command `c`, taken from joint `topic_joint`'s command topic (1..n), received
  /// at `receive_ns`, during the current tick; counts it.
  CommandAction on_command(const dds::CommandSample& c, std::uint16_t topic_joint,
                           std::int64_t receive_ns) noexcept;

  /// What joint `joint`'s (1..n) command reader saw so far (dds::ReaderHealth, as plain numbers):
  /// the first deadline miss since the joint's last command and every rise of the lost-writer
  /// count become DriveEvents (at `deadline_miss_ns` / `writer_lost_ns`). Real-time safe.
  void on_command_health(std::uint16_t joint, std::uint64_t deadline_misses,
                         std::int64_t deadline_miss_ns, std::uint64_t writers_lost,
                         std::int64_t writer_lost_ns) noexcept;

  /// Where the current tick stands at `now_ns`.
  TickState poll(std::int64_t now_ns) const noexcept;
  /// When the current tick stops waiting (ns): lockstep, its start + the timeout; realtime, the
  /// end of its sample.
  std::int64_t deadline_ns() const noexcept { return deadline_ns_; }
  /// Joints whose command of the current tick has not arrived (1..n), how many there are.
  int pending() const noexcept { return pending_; }
  /// The joints (1..n, ascending) whose command of the current tick has not arrived.
  std::span<const std::uint16_t> missing_joints() noexcept;

  /// Ends the waiting of the current tick. Realtime: counts the joints that missed it. Lockstep:
  /// nothing to count (returns {}).
  SampleEnd close_sample() noexcept;
  /// The tick's physics is done (`now_ns`): records its wall time and counts it as complete.
  void complete_tick(std::int64_t now_ns) noexcept;

  /// Per-tick statistics of the current tick: CPU time in CVODE (added up over the pieces of a
  /// sample) and the time to measure and publish the n states (ns).
  void add_physics_ns(std::int64_t ns) noexcept;
  void set_publish_ns(std::int64_t ns) noexcept;

  const TickCounters& counters() const noexcept { return c_; }
  /// Realtime: per joint (0-based), the ticks whose command missed its sample.
  std::span<const std::uint64_t> missed_per_joint() const noexcept { return missed_; }
  std::uint64_t missed_total() const noexcept;
  /// Per joint (0-based): what its drive applies now (V), its state, the times it went safe, the
  /// ticks it spent in its safe law, the commands refused (foreign on its topic, stale, duplicate,
  /// future, not finite) and the command deadline misses last reported (on_command_health).
  std::span<const double> applied_u() const noexcept { return applied_u_; }
  std::span<const dds::DriveState> drive() const noexcept { return drive_; }
  std::span<const std::uint64_t> watchdog_trips() const noexcept { return trips_; }
  std::span<const std::uint64_t> safe_ticks() const noexcept { return safe_ticks_; }
  std::span<const std::uint64_t> refused_per_joint() const noexcept { return refused_; }
  std::span<const std::uint64_t> deadline_misses_per_joint() const noexcept {
    return deadline_misses_;
  }
  /// Per joint: command writers lost so far (last reported with on_command_health).
  std::span<const std::uint64_t> writers_lost_per_joint() const noexcept { return writers_lost_; }
  /// The drive events so far, in order (at most kMaxDriveEvents).
  std::span<const DriveEvent> drive_events() const noexcept { return {events_.data(), n_events_}; }
  /// Increases with every drive event (also those not kept): "something a status shows changed".
  std::uint64_t drive_event_count() const noexcept { return n_events_ + c_.drive_events_dropped; }
  /// Per completed tick (ticks_done entries, ns): CVODE time, measure + publish time, and the
  /// tick's wall time (begin_tick to complete_tick).
  std::span<const std::int64_t> physics_ns() const noexcept { return done(physics_ns_); }
  std::span<const std::int64_t> publish_ns() const noexcept { return done(publish_ns_); }
  std::span<const std::int64_t> tick_wall_ns() const noexcept { return done(wall_ns_); }

 private:
  CommandAction lockstep_command(const dds::CommandSample& c, int i) noexcept;
  CommandAction realtime_command(const dds::CommandSample& c, int i,
                                 std::int64_t receive_ns) noexcept;
  CommandAction drop(CommandVerdict verdict, int joint) noexcept;
  CommandAction apply(const dds::CommandSample& c, int i) noexcept;
  double safe_voltage(std::size_t i, double thetad) const noexcept;
  void event(DriveEvent::Kind kind, std::size_t i, std::int64_t at_ns, double u) noexcept;
  std::span<const std::int64_t> done(const std::vector<std::int64_t>& v) const noexcept {
    return {v.data(), static_cast<std::size_t>(c_.ticks_done)};
  }

  TickSchedulerOptions o_;
  TickCounters c_;
  std::uint64_t k_ = 0;           // tick in progress
  std::int64_t start_ns_ = 0;     // realtime: ideal start of tick 0
  std::int64_t begin_ns_ = 0;     // when the current tick began
  std::int64_t deadline_ns_ = 0;  // see deadline_ns()
  int pending_ = 0;
  std::vector<bool> got_;                   // per joint: command of the current tick applied
  std::vector<std::int64_t> last_applied_;  // realtime, per joint: tick of the last applied (-1)
  std::vector<std::uint64_t> missed_;       // realtime, per joint
  std::vector<std::uint16_t> missing_;      // missing_joints()' buffer (n)
  std::vector<double> applied_u_;           // per joint: what the drive applies now (V)
  std::vector<dds::DriveState> drive_;      // per joint
  std::vector<std::int64_t> fed_ns_;        // per joint: last command with gains (watchdog)
  std::vector<std::int64_t> fed_tick_;      // per joint: the tick in which it arrived (watchdog)
  std::int64_t watchdog_ticks_ = 0;         // watchdog_ns / period_ns
  std::vector<std::int64_t> seen_ns_;       // per joint: last command of any kind (0: none)
  std::vector<std::uint64_t> trips_, safe_ticks_, refused_, deadline_misses_, writers_lost_;
  std::vector<bool> missed_reported_;  // per joint: a deadline event since the last command
  std::vector<DriveEvent> events_;     // kMaxDriveEvents, preallocated
  std::size_t n_events_ = 0;
  std::size_t n_miss_events_ = 0;  // of which deadline misses (≤ kMaxDeadlineMissEvents)
  std::vector<std::int64_t> physics_ns_, publish_ns_, wall_ns_;  // per tick (ticks)
};

}  // namespace jointnet::plant
