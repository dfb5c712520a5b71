// The plant node, a thin shell. DDS listeners (in jointnet::dds::Reader) only copy samples into
// value types and wake `wake`; this thread measures and publishes the states, hands every command
// to the TickScheduler, does what it answers with the PlantStepper / SampleIntegrator, records
// the trace, posts the status and prints plant_summary(). No decision about a command or a
// drive is taken here.
#include "plant_node.hpp"

#include <time.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "jointnet/dds/status_board.hpp"
#include "jointnet/node/freeze.hpp"
#include "jointnet/node/log.hpp"
#include "jointnet/plant/plant_stepper.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "jointnet/text.hpp"
#include "plant_setup.hpp"
#include "plant_summary.hpp"
#include "status_mailbox.hpp"
#include "status_publisher.hpp"
#include "trace_recorder.hpp"

namespace jointnet::plant {

namespace {

using Clock = std::chrono::steady_clock;  // CLOCK_MONOTONIC, as dds::monotonic_ns()

Clock::time_point at_ns(std::int64_t ns) {
  return Clock::time_point(
      std::chrono::duration_cast<Clock::duration>(std::chrono::nanoseconds(ns)));
}

void sleep_until_ns(std::int64_t ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1000000000);
  ts.tv_nsec = static_cast<long>(ns % 1000000000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

bool has_gains(const dds::StatusSample& s) { return s.active_version > 0; }

class PlantNode {
 public:
  PlantNode(const PlantNodeOptions& o, dds::Notifier& wake, node::RealtimeReport rt)
      : o_(o),
        wake_(wake),
        rt_(std::move(rt)),
        log_("jointnet-plant", o.node.log_level()),
        model_(RobotModel::load(o.robot)),
        n_(model_.num_joints()),
        board_(n_),
        s_(std::make_unique<Session>(o, model_, phase_duration_s(0))),
        dds_(std::make_unique<Shell>(o, n_, wake, s_->mailbox)),
        health_base_(static_cast<std::size_t>(n_)),
        last_turn_ns_(dds::monotonic_ns()) {
    const dds::Participant& participant = dds_->participant;
    log_.info(
        "started: robot %s (%d joints, T = %g s), mode %s, %llu ticks%s, session %llu, domain "
        "%d, profile %s, QoS %s; watchdog %d ms, safe law %s",
        model_.name().c_str(), n_, s_->stepper.period_s(), to_string(o.mode),
        static_cast<unsigned long long>(s_->sched.options().ticks),
        phases() > 1 ? (" in phase 1 of " + std::to_string(phases())).c_str() : "",
        static_cast<unsigned long long>(s_->id), participant.domain(),
        participant.profile().c_str(), participant.qos_file().string().c_str(), o.watchdog_ms,
        describe(o.safe_law).c_str());
    log_.info("%s", participant.event_thread().describe().c_str());
    if (o.node.impairment.active())
      log_.info("impairment %s (seed %llu) on %s%s", dds::describe(o.node.impairment).c_str(),
                static_cast<unsigned long long>(o.node.impairment.seed),
                dds_->commands.at(1).impaired() ? "the command readers" : "no command reader",
                dds_->status.at(1).impaired() ? " and the status readers" : "");
  }

  /// One run, or with --phase-durations one session per phase: each from the home equilibrium
  /// with a new session id, once every agent runs the phase's reference; one summary per phase.
  int run(const node::ShutdownSignal& shutdown) {
    int rc = kExitOk;
    for (std::size_t p = 0; p < phases() && rc == kExitOk; ++p) {
      if (p > 0) next_session(p);
      s_->mailbox.post(s_->sched, false);
      rc = wait_for_agents(shutdown, p);
      const auto start = Clock::now();
      if (rc == kExitOk)
        rc = o_.mode == PlantMode::kLockstep ? lockstep(shutdown) : realtime(shutdown);
      wall_s_ = std::chrono::duration<double>(Clock::now() - start).count();
      finish(rc, p);
    }
    return rc;
  }

 private:
  /// What one run (or one phase) of the plant has of its own: a session from the home
  /// equilibrium, with its own id, scheduler, integrator, trace and status.
  struct Session {
    Session(const PlantNodeOptions& o, const RobotModel& model, double duration_s)
        : sched(scheduler_options(o, model, duration_s)),
          id(new_session_id()),
          stepper(model, PlantOptions{o.ideal_sensors, {.integrator = o.integrator}, {}}),
          sample(stepper),
          u(Eigen::VectorXd::Zero(model.num_joints())),
          trace(model.num_joints(), stepper.period_s(),
                static_cast<std::size_t>(sched.options().ticks), o.mode == PlantMode::kRealtime),
          mailbox(model.num_joints(), id, o.mode == PlantMode::kRealtime) {}
    TickScheduler sched;
    std::uint64_t id;
    PlantStepper stepper;
    SampleIntegrator sample;  // realtime: splits each sample at the command arrivals
    Eigen::VectorXd u;        // lockstep: the voltages held over the sample
    TraceRecorder trace;
    StatusMailbox mailbox;  // loop thread -> status thread, lock-free
  };

  std::size_t phases() const noexcept {
    return o_.phase_durations_s.empty() ? 1 : o_.phase_durations_s.size();
  }
  double phase_duration_s(std::size_t p) const {
    return o_.phase_durations_s.empty() ? o_.duration_s : o_.phase_durations_s.at(p);
  }

  /// Phase p (> 0): a new session on the same participant and endpoints. The agents take a state
  /// of another session only after the last one has been silent for a while (AgentIntake, 20 ms):
  /// the wait for the phase's references is longer than that, and kSessionGap makes sure.
  void next_session(std::size_t p) {
    static constexpr auto kSessionGap = std::chrono::milliseconds(25);  // StateScreen: 20 ms
    std::this_thread::sleep_for(kSessionGap);
    dds_->status_pub.reset();  // retired by finish(); it reads the old session's mailbox
    status_write_ns_.clear();
    for (int j = 1; j <= n_; ++j) {  // this session's counts start from the readers' counts now
      const dds::ReaderHealth h = dds_->commands.health(static_cast<std::uint16_t>(j));
      dds::ReaderHealth& base = health_base_[static_cast<std::size_t>(j - 1)];
      base.deadline_misses = 0 - h.deadline_misses;  // modulo 2^64: base + h counts from here
      base.writers_lost = 0 - h.writers_lost;
    }
    s_ = std::make_unique<Session>(o_, model_, phase_duration_s(p));
    if (o_.status_period_ms > 0)
      dds_->status_pub.emplace(dds_->participant, s_->mailbox, o_.status_period_ms);
    log_.info(
        "phase %zu of %zu: session %llu, %llu ticks; waiting for every agent to run "
        "reference v%zu",
        p + 1, phases(), static_cast<unsigned long long>(s_->id),
        static_cast<unsigned long long>(s_->sched.options().ticks), p + 1);
  }

  /// The node's DDS side: re-created whole after a freeze (rebuild_if_frozen); the model, the
  /// scheduler, the integrator, the trace and the session outlive it.
  struct Shell {
    Shell(const PlantNodeOptions& o, int n, dds::Notifier& wake, const StatusMailbox& mailbox)
        : participant(o.node.participant("jointnet-plant")),
          states(participant, n),
          commands(participant, n, &wake, dds::CommandTopic::kReaderProfile, 64),
          status(participant, n, &wake, dds::StatusTopic::kReaderProfile, 16) {
      if (o.status_period_ms > 0) status_pub.emplace(participant, mailbox, o.status_period_ms);
    }
    dds::Participant participant;
    dds::JointWriters<dds::StateTopic> states;      // one per joint: jointnet/j<i>/state
    dds::JointReaders<dds::CommandTopic> commands;  // jointnet/j<i>/command
    dds::JointReaders<dds::StatusTopic> status;     // jointnet/j<i>/status
    std::optional<StatusPublisher> status_pub;      // jointnet/plant/status, its own thread
  };

  /// After a freeze longer than the participant lease (jointnet/node/freeze.hpp: the agents would
  /// never hear this plant again) the DDS side is re-created, as the agent's is. The session, the
  /// tick count and the physics go on; the drives, in their safe law by then, are taken over by
  /// the agents at their applied voltage.
  /// Called at every realtime tick's start and every turn of the wait for the agents (both turn
  /// at least every 20 ms); not real-time code when it rebuilds (a frozen tick is late anyway).
  /// Not in lockstep: there the old participant's states of the tick in progress would be lost
  /// with it and the tick's timeout counts the freeze, so a rebuild alone does not resume the
  /// run. Returns true if it re-created the participant.
  bool rebuild_if_frozen() {
    const std::int64_t now = dds::monotonic_ns();
    const std::int64_t gap = now - last_turn_ns_;
    last_turn_ns_ = now;
    if (!node::frozen_past_lease(gap, dds_->participant.lease_ns(), log_)) return false;
    for (int j = 1; j <= n_; ++j) {  // the counts run on across shells
      const dds::ReaderHealth h = dds_->commands.health(static_cast<std::uint16_t>(j));
      dds::ReaderHealth& base = health_base_[static_cast<std::size_t>(j - 1)];
      base.deadline_misses += h.deadline_misses;
      base.writers_lost += h.writers_lost;
    }
    retire_status_publisher();
    dds_.reset();  // the old participant leaves first (its peers drop what they still hold)
    dds_ = std::make_unique<Shell>(o_, n_, wake_, s_->mailbox);
    ++rebuilds_;
    log_.info("DDS participant re-created (%llu so far) at tick %llu; waiting for the agents",
              static_cast<unsigned long long>(rebuilds_),
              static_cast<unsigned long long>(s_->sched.next_tick()));
    last_turn_ns_ = dds::monotonic_ns();
    return true;
  }

  /// Stops the shell's PlantStatus thread and keeps its write times for the summary.
  void retire_status_publisher() {
    if (!dds_->status_pub) return;
    dds_->status_pub->finish();
    const auto& w = dds_->status_pub->write_ns();
    status_write_ns_.insert(status_write_ns_.end(), w.begin(), w.end());
  }

  /// Waits until n state readers and n command writers are matched (and, with --require-gains,
  /// every joint's AgentStatus reports active gains; with --phase-durations, before phase p also
  /// that every agent runs reference version p + 1, the version the launcher gives phase p).
  int wait_for_agents(const node::ShutdownSignal& shutdown, std::size_t p) {
    const auto deadline = Clock::now() + std::chrono::milliseconds(o_.discovery_timeout_ms);
    dds::Received<dds::StatusSample> s;
    std::uint16_t topic_joint = 0;
    const auto version = static_cast<std::uint32_t>(p + 1);
    const auto runs_reference = [version](const dds::StatusSample& st) {
      return st.reference_version == version;
    };
    last_turn_ns_ = dds::monotonic_ns();  // a lockstep phase before this one is not a freeze
    for (;;) {
      const std::uint64_t seen = wake_.generation();
      rebuild_if_frozen();
      Shell& d = *dds_;
      while (d.status.take(s, &topic_joint)) board_.update(s.value, topic_joint);
      const bool gains_ok = !o_.require_gains || board_.all(has_gains);
      const bool reference_ok = o_.phase_durations_s.empty() || board_.all(runs_reference);
      if (d.states.joints_matched() >= n_ && d.commands.joints_matched() >= n_ && gains_ok &&
          reference_ok) {
        log_.info(
            "every joint's state topic has a reader and its command topic a writer (%d state "
            "readers, %d command writers)%s%s; running",
            d.states.matched(), d.commands.matched(),
            o_.require_gains ? ", every joint has active gains" : "",
            o_.phase_durations_s.empty()
                ? ""
                : (", every agent runs reference v" + std::to_string(version)).c_str());
        return kExitOk;
      }
      if (shutdown.requested()) return kExitInterrupted;
      if (Clock::now() >= deadline) {
        const std::string no_gains = dds::StatusBoard::list(board_.missing(has_gains));
        const std::string no_reference = dds::StatusBoard::list(board_.missing(runs_reference));
        log_.error(
            "after %d ms only %d of %d state readers and %d of %d command writers are matched%s%s"
            "%s "
            "(are the %d jointnet-agent processes running on domain %d?)",
            o_.discovery_timeout_ms, d.states.joints_matched(), n_, d.commands.joints_matched(), n_,
            gains_ok ? "" : "; no active gains reported by joints ",
            gains_ok ? "" : no_gains.c_str(),
            reference_ok ? ""
                         : ("; reference v" + std::to_string(version) + " (phase " +
                            std::to_string(p + 1) + ") not run by joints " + no_reference)
                               .c_str(),
            n_, d.participant.domain());
        return kExitDiscovery;
      }
      // Matching is not signalled on `wake_`: poll it, bounded by the deadline.
      wake_.wait_until(seen, std::min(deadline, Clock::now() + std::chrono::milliseconds(20)));
    }
  }

  /// Measures state k, records it, runs the drive watchdog and publishes the n states with what
  /// each drive applies now (u_applied, drive) and the session.
  void publish_states(std::uint64_t k) {
    const std::int64_t t0 = dds::monotonic_ns();
    const Eigen::VectorXd& m = s_->stepper.measure();
    s_->trace.record_state(k, s_->stepper.time(), s_->stepper.state(), m);
    if (o_.mode == PlantMode::kRealtime) drives(k, m, t0);
    dds::StateSample s;
    s.tick = k;
    s.sim_time_s = s_->stepper.time();
    s.session_id = s_->id;
    for (int i = 0; i < n_; ++i) {
      const auto iz = static_cast<std::size_t>(i);
      s.joint_id = static_cast<std::uint16_t>(i + 1);
      s.q = m[i];
      s.qd = m[n_ + i];
      s.theta = m[2 * n_ + i];
      s.thetad = m[3 * n_ + i];
      s.u_applied = s_->sched.applied_u()[iz];
      s.drive = s_->sched.drive()[iz];
      s.publish_ns = dds::monotonic_ns();
      if (!dds_->states.write(s))
        log_.warn_every(refused_state_, s.publish_ns,
                        "DDS refused the state of joint %d, tick %llu", i + 1,
                        static_cast<unsigned long long>(k));
      s_->trace.record_state_publish(k, i, s.publish_ns);
    }
    s_->sched.set_publish_ns(dds::monotonic_ns() - t0);
  }

  /// Realtime, tick k's start: the scheduler's drive watchdog; every drive's voltage is held from
  /// offset 0 (the holding voltage before the first command, a safe joint's safe law).
  void drives(std::uint64_t k, const Eigen::VectorXd& m, std::int64_t now) {
    const DriveUpdate d =
        s_->sched.update_drives(now, {m.data() + 3 * n_, static_cast<std::size_t>(n_)});
    for (int i = 0; i < n_; ++i) {
      const auto iz = static_cast<std::size_t>(i);
      s_->sample.apply(i, s_->sched.applied_u()[iz], 0.0);  // at the sample's start: no integration
      if (s_->sched.drive()[iz] == dds::DriveState::kSafe)
        s_->trace.record_safe(k, i, s_->sched.applied_u()[iz]);
    }
    if (d.went_safe > 0)
      log_.warn_every(went_safe_, now,
                      "tick %llu: %d joint(s) without a command for %d ms (--watchdog-ms): "
                      "drive in its safe law (%s); %d joint(s) safe",
                      static_cast<unsigned long long>(k), d.went_safe, o_.watchdog_ms,
                      describe(o_.safe_law).c_str(), d.safe);
  }

  int solver_failed(const SimStatus& st) {
    log_.error("CVODE failed in tick %llu (t = %.6f s): %s (%d)",
               static_cast<unsigned long long>(s_->sched.tick()), s_->stepper.time(), st.name,
               st.flag);
    return kExitSolver;
  }

  /// Does what the scheduler answered to command `c`. Returns false if CVODE failed.
  bool act(const CommandAction& a, const dds::Received<dds::CommandSample>& c,
           std::uint16_t topic_joint) {
    if (a.verdict == CommandVerdict::kForeign || a.verdict == CommandVerdict::kBadValue)
      log_.warn_every(refused_, c.receive_ns,
                      "ignored a command for joint %u on the command topic of joint %u (%s); "
                      "%llu foreign and %llu bad values so far",
                      c.value.joint_id, topic_joint, to_string(a.verdict),
                      static_cast<unsigned long long>(s_->sched.counters().foreign),
                      static_cast<unsigned long long>(s_->sched.counters().bad_value));
    if (!a.apply()) return true;  // stale, duplicate, future, safe-held: counted by the scheduler
    s_->trace.record_command(c.value, a.joint, c.receive_ns);
    if (o_.mode == PlantMode::kLockstep) {
      s_->u[a.joint] = a.u;  // held over the whole sample
      return true;
    }
    double offset = 0.0;
    const std::int64_t t0 = dds::monotonic_ns();
    const SimStatus st = s_->sample.apply(a.joint, a.u, a.offset_s, &offset);
    s_->sched.add_physics_ns(dds::monotonic_ns() - t0);
    if (!st.ok()) {
      solver_failed(st);
      return false;
    }
    s_->trace.record_apply_offset(
        c.value.tick, a.joint, static_cast<double>(a.ticks_late) * s_->stepper.period_s() + offset);
    if (a.ends_safe)
      log_.info_every(resumed_, c.receive_ns,
                      "tick %llu: commands of joint %d again: its drive leaves the safe law",
                      static_cast<unsigned long long>(s_->sched.tick()), a.joint + 1);
    return true;
  }

  /// Takes the current tick's commands until the scheduler stops waiting or a shutdown is asked
  /// for; `state` is where the tick stands. Returns false if CVODE failed.
  bool collect(const node::ShutdownSignal& shutdown, TickState& state) {
    dds::Received<dds::CommandSample> c;
    std::uint16_t topic_joint = 0;
    for (;;) {
      const std::uint64_t seen = wake_.generation();
      while (dds_->commands.take(c, &topic_joint))
        if (!act(s_->sched.on_command(c.value, topic_joint, c.receive_ns), c, topic_joint))
          return false;
      state = s_->sched.poll(dds::monotonic_ns());
      if (state != TickState::kWaiting || shutdown.requested()) return true;
      wake_.wait_until(seen, at_ns(s_->sched.deadline_ns()));
    }
  }

  /// After each tick: what the command readers saw of their writers (deadline misses, lost
  /// writers) to the scheduler, and the status to the mailbox (atomic loads and stores only).
  void after_tick() noexcept {
    for (int j = 1; j <= n_; ++j) {
      const dds::ReaderHealth h = dds_->commands.health(static_cast<std::uint16_t>(j));
      const dds::ReaderHealth& base = health_base_[static_cast<std::size_t>(j - 1)];
      s_->sched.on_command_health(static_cast<std::uint16_t>(j),
                                  base.deadline_misses + h.deadline_misses, h.last_deadline_miss_ns,
                                  base.writers_lost + h.writers_lost, h.last_writer_lost_ns);
    }
    s_->mailbox.post(s_->sched, true);
  }

  /// Lockstep: publish state k, wait for the n commands of tick k, advance T with them held.
  int lockstep(const node::ShutdownSignal& shutdown) {
    while (!s_->sched.done()) {
      const std::uint64_t k = s_->sched.begin_tick(dds::monotonic_ns());
      publish_states(k);
      TickState state = TickState::kWaiting;
      if (!collect(shutdown, state)) return kExitSolver;
      if (state != TickState::kComplete && shutdown.requested()) return kExitInterrupted;
      if (state == TickState::kTimeout) return lockstep_timeout(k);
      s_->sched.close_sample();
      const std::int64_t t0 = dds::monotonic_ns();
      const SimStatus st = s_->stepper.advance(s_->u, s_->stepper.period_s());
      s_->sched.add_physics_ns(dds::monotonic_ns() - t0);
      if (!st.ok()) return solver_failed(st);
      s_->sched.complete_tick(dds::monotonic_ns());
      after_tick();
    }
    return kExitOk;
  }

  int lockstep_timeout(std::uint64_t k) {
    const auto missing = s_->sched.missing_joints();
    const std::string joints =
        dds::StatusBoard::list(std::vector<int>(missing.begin(), missing.end()));
    log_.error(
        "lockstep timeout: no command of tick %llu from joint(s) %s within %d ms "
        "(--lockstep-timeout-ms); is every jointnet-agent running with gains?",
        static_cast<unsigned long long>(k), joints.c_str(), o_.lockstep_timeout_ms);
    return kExitLockstepTimeout;
  }

  /// Realtime: tick k at its absolute time; each command applied at its arrival in the sample.
  int realtime(const node::ShutdownSignal& shutdown) {
    s_->sched.start(dds::monotonic_ns());
    while (!s_->sched.done()) {
      const std::uint64_t next = s_->sched.next_tick();
      sleep_until_ns(s_->sched.tick_start_ns(next));
      rebuild_if_frozen();
      const std::int64_t woke = dds::monotonic_ns();
      const std::uint64_t k = s_->sched.begin_tick(woke);
      s_->trace.record_tick_timing(k, s_->sched.tick_start_ns(k), woke);
      if (shutdown.requested()) return kExitInterrupted;
      s_->sample.begin();
      publish_states(k);
      TickState state = TickState::kWaiting;
      if (!collect(shutdown, state)) return kExitSolver;
      s_->sched.close_sample();
      const std::int64_t t0 = dds::monotonic_ns();
      const SimStatus st = s_->sample.finish();
      s_->sched.add_physics_ns(dds::monotonic_ns() - t0);
      if (!st.ok()) return solver_failed(st);
      s_->sched.complete_tick(dds::monotonic_ns());
      after_tick();
      if (shutdown.requested()) return kExitInterrupted;
    }
    return kExitOk;
  }

  /// The final status, the trace (if asked for) and the JSON summary on stdout (one line per
  /// phase with --phase-durations, with `phase` and `phases`).
  void finish(int rc, std::size_t p) {
    if (rc == kExitInterrupted)
      log_.warn("interrupted by signal after %llu ticks",
                static_cast<unsigned long long>(s_->sched.counters().ticks_done));
    s_->mailbox.post(s_->sched, false);
    retire_status_publisher();
    PlantRunInfo info = run_info(rc);
    if (!o_.trace.empty()) {
      const std::string path = phase_trace_path(o_.trace, p + 1);
      try {
        s_->trace.write(path);
        info.trace_path = path;
      } catch (const std::exception& e) {
        log_.error("%s", e.what());
      }
    }
    nlohmann::json summary = plant_summary(info, s_->sched, s_->trace.trace());
    if (!o_.phase_durations_s.empty()) {
      summary["phase"] = p + 1;
      summary["phases"] = phases();
    }
    std::cout << summary.dump() << std::endl;
  }

  /// The run's facts beyond the scheduler and the trace, for plant_summary().
  PlantRunInfo run_info(int rc) {
    PlantRunInfo r;
    r.exit_code = rc;
    r.wall_s = wall_s_;
    r.period_s = s_->stepper.period_s();
    r.session_id = s_->id;
    r.participant_rebuilds = rebuilds_;
    r.watchdog_ms = o_.watchdog_ms;
    r.safe_law = o_.safe_law;
    r.qos_profile = dds_->participant.profile();
    r.qos_variant = dds_->participant.qos_variant();
    r.event_thread = dds_->participant.event_thread().describe();
    r.realtime = rt_.items;
    r.status_write_ns = status_write_ns_;
    if (o_.node.impairment.active())  // (of the last participant, after a rebuild)
      r.impairment = command_impairment(o_.node.impairment, dds_->commands);
    const auto s = s_->stepper.simulator().stats();
    r.integrator = plant::integrator_name(o_.integrator);
    r.integrator_steps = s.steps;
    r.integrator_rhs_evals = s.rhs_evals;
    r.integrator_reinits = s.reinits;
    return r;
  }

  PlantNodeOptions o_;
  dds::Notifier& wake_;
  node::RealtimeReport rt_;
  node::Logger log_;
  RobotModel model_;
  int n_;
  dds::StatusBoard board_;  // the latest AgentStatus per joint
  std::unique_ptr<Session> s_;
  std::unique_ptr<Shell> dds_;
  std::vector<dds::ReaderHealth> health_base_;  // per joint: the shells before this one
  std::vector<std::int64_t> status_write_ns_;   // of the status publishers that finished
  std::int64_t last_turn_ns_;                   // the loop's last turn (rebuild_if_frozen)
  std::uint64_t rebuilds_ = 0;
  node::RateLimit refused_, refused_state_, went_safe_, resumed_;  // periodic-path warnings
  double wall_s_ = 0.0;
};

}  // namespace

int run_plant(const PlantNodeOptions& options, dds::Notifier& wake,
              const node::ShutdownSignal& shutdown) {
  check_phases(options);
  node::RealtimeReport rt = node::apply_realtime(options.node.realtime);
  if (!rt.items.empty()) {
    const node::Logger log("jointnet-plant", options.node.log_level());
    if (rt.all_ok())
      log.info("%s", rt.describe().c_str());
    else
      log.warn("%s", rt.describe().c_str());
  }
  PlantNode node(options, wake, std::move(rt));
  return node.run(shutdown);
}

}  // namespace jointnet::plant
