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
        sched_(scheduler_options(o, model_)),
        session_(new_session_id()),
        board_(n_),
        stepper_(model_, PlantOptions{o.ideal_sensors, {.integrator = o.integrator}, {}}),
        sample_(stepper_),
        u_(Eigen::VectorXd::Zero(n_)),
        trace_(n_, stepper_.period_s(), static_cast<std::size_t>(sched_.options().ticks),
               o.mode == PlantMode::kRealtime),
        mailbox_(n_, session_, o.mode == PlantMode::kRealtime),
        dds_(std::make_unique<Shell>(o, n_, wake, mailbox_)),
        health_base_(static_cast<std::size_t>(n_)),
        last_turn_ns_(dds::monotonic_ns()) {
    const dds::Participant& participant = dds_->participant;
    log_.info(
        "started: robot %s (%d joints, T = %g s), mode %s, %llu ticks, session %llu, domain %d, "
        "profile %s, QoS %s; watchdog %d ms, safe law %s",
        model_.name().c_str(), n_, stepper_.period_s(), to_string(o.mode),
        static_cast<unsigned long long>(sched_.options().ticks),
        static_cast<unsigned long long>(session_), participant.domain(),
        participant.profile().c_str(), participant.qos_file().string().c_str(), o.watchdog_ms,
        describe(o.safe_law).c_str());
    if (o.node.impairment.active())
      log_.info("impairment %s (seed %llu) on %s%s", dds::describe(o.node.impairment).c_str(),
                static_cast<unsigned long long>(o.node.impairment.seed),
                dds_->commands.at(1).impaired() ? "the command readers" : "no command reader",
                dds_->status.at(1).impaired() ? " and the status readers" : "");
  }

  int run(const node::ShutdownSignal& shutdown) {
    mailbox_.post(sched_, false);
    int rc = wait_for_agents(shutdown);
    const auto start = Clock::now();
    if (rc == kExitOk)
      rc = o_.mode == PlantMode::kLockstep ? lockstep(shutdown) : realtime(shutdown);
    wall_s_ = std::chrono::duration<double>(Clock::now() - start).count();
    finish(rc);
    return rc;
  }

 private:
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
    dds_ = std::make_unique<Shell>(o_, n_, wake_, mailbox_);
    ++rebuilds_;
    log_.info("DDS participant re-created (%llu so far) at tick %llu; waiting for the agents",
              static_cast<unsigned long long>(rebuilds_),
              static_cast<unsigned long long>(sched_.next_tick()));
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
  /// every joint's AgentStatus reports active gains).
  int wait_for_agents(const node::ShutdownSignal& shutdown) {
    const auto deadline = Clock::now() + std::chrono::milliseconds(o_.discovery_timeout_ms);
    dds::Received<dds::StatusSample> s;
    std::uint16_t topic_joint = 0;
    for (;;) {
      const std::uint64_t seen = wake_.generation();
      rebuild_if_frozen();
      Shell& d = *dds_;
      while (d.status.take(s, &topic_joint)) board_.update(s.value, topic_joint);
      const bool gains_ok = !o_.require_gains || board_.all(has_gains);
      if (d.states.joints_matched() >= n_ && d.commands.joints_matched() >= n_ && gains_ok) {
        log_.info(
            "every joint's state topic has a reader and its command topic a writer (%d state "
            "readers, %d command writers)%s; running",
            d.states.matched(), d.commands.matched(),
            o_.require_gains ? ", every joint has active gains" : "");
        return kExitOk;
      }
      if (shutdown.requested()) return kExitInterrupted;
      if (Clock::now() >= deadline) {
        const std::string no_gains = dds::StatusBoard::list(board_.missing(has_gains));
        log_.error(
            "after %d ms only %d of %d state readers and %d of %d command writers are matched%s%s "
            "(are the %d jointnet-agent processes running on domain %d?)",
            o_.discovery_timeout_ms, d.states.joints_matched(), n_, d.commands.joints_matched(), n_,
            gains_ok ? "" : "; no active gains reported by joints ",
            gains_ok ? "" : no_gains.c_str(), n_, d.participant.domain());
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
    const Eigen::VectorXd& m = stepper_.measure();
    trace_.record_state(k, stepper_.time(), stepper_.state(), m);
    if (o_.mode == PlantMode::kRealtime) drives(k, m, t0);
    dds::StateSample s;
    s.tick = k;
    s.sim_time_s = stepper_.time();
    s.session_id = session_;
    for (int i = 0; i < n_; ++i) {
      const auto iz = static_cast<std::size_t>(i);
      s.joint_id = static_cast<std::uint16_t>(i + 1);
      s.q = m[i];
      s.qd = m[n_ + i];
      s.theta = m[2 * n_ + i];
      s.thetad = m[3 * n_ + i];
      s.u_applied = sched_.applied_u()[iz];
      s.drive = sched_.drive()[iz];
      s.publish_ns = dds::monotonic_ns();
      if (!dds_->states.write(s))
        log_.warn_every(refused_state_, s.publish_ns,
                        "DDS refused the state of joint %d, tick %llu", i + 1,
                        static_cast<unsigned long long>(k));
      trace_.record_state_publish(k, i, s.publish_ns);
    }
    sched_.set_publish_ns(dds::monotonic_ns() - t0);
  }

  /// Realtime, tick k's start: the scheduler's drive watchdog; every drive's voltage is held from
  /// offset 0 (the holding voltage before the first command, a safe joint's safe law).
  void drives(std::uint64_t k, const Eigen::VectorXd& m, std::int64_t now) {
    const DriveUpdate d =
        sched_.update_drives(now, {m.data() + 3 * n_, static_cast<std::size_t>(n_)});
    for (int i = 0; i < n_; ++i) {
      const auto iz = static_cast<std::size_t>(i);
      sample_.apply(i, sched_.applied_u()[iz], 0.0);  // at the sample's start: no integration
      if (sched_.drive()[iz] == dds::DriveState::kSafe)
        trace_.record_safe(k, i, sched_.applied_u()[iz]);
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
               static_cast<unsigned long long>(sched_.tick()), stepper_.time(), st.name, st.flag);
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
                      static_cast<unsigned long long>(sched_.counters().foreign),
                      static_cast<unsigned long long>(sched_.counters().bad_value));
    if (!a.apply()) return true;  // stale, duplicate, future, safe-held: counted by the scheduler
    trace_.record_command(c.value, a.joint, c.receive_ns);
    if (o_.mode == PlantMode::kLockstep) {
      u_[a.joint] = a.u;  // held over the whole sample
      return true;
    }
    double offset = 0.0;
    const std::int64_t t0 = dds::monotonic_ns();
    const SimStatus st = sample_.apply(a.joint, a.u, a.offset_s, &offset);
    sched_.add_physics_ns(dds::monotonic_ns() - t0);
    if (!st.ok()) {
      solver_failed(st);
      return false;
    }
    trace_.record_apply_offset(c.value.tick, a.joint,
                               static_cast<double>(a.ticks_late) * stepper_.period_s() + offset);
    if (a.ends_safe)
      log_.info_every(resumed_, c.receive_ns,
                      "tick %llu: commands of joint %d again: its drive leaves the safe law",
                      static_cast<unsigned long long>(sched_.tick()), a.joint + 1);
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
        if (!act(sched_.on_command(c.value, topic_joint, c.receive_ns), c, topic_joint))
          return false;
      state = sched_.poll(dds::monotonic_ns());
      if (state != TickState::kWaiting || shutdown.requested()) return true;
      wake_.wait_until(seen, at_ns(sched_.deadline_ns()));
    }
  }

  /// After each tick: what the command readers saw of their writers (deadline misses, lost
  /// writers) to the scheduler, and the status to the mailbox (atomic loads and stores only).
  void after_tick() noexcept {
    for (int j = 1; j <= n_; ++j) {
      const dds::ReaderHealth h = dds_->commands.health(static_cast<std::uint16_t>(j));
      const dds::ReaderHealth& base = health_base_[static_cast<std::size_t>(j - 1)];
      sched_.on_command_health(static_cast<std::uint16_t>(j),
                               base.deadline_misses + h.deadline_misses, h.last_deadline_miss_ns,
                               base.writers_lost + h.writers_lost, h.last_writer_lost_ns);
    }
    mailbox_.post(sched_, true);
  }

  /// Lockstep: publish state k, wait for the n commands of tick k, advance T with them held.
  int lockstep(const node::ShutdownSignal& shutdown) {
    while (!sched_.done()) {
      const std::uint64_t k = sched_.begin_tick(dds::monotonic_ns());
      publish_states(k);
      TickState state = TickState::kWaiting;
      if (!collect(shutdown, state)) return kExitSolver;
      if (state != TickState::kComplete && shutdown.requested()) return kExitInterrupted;
      if (state == TickState::kTimeout) return lockstep_timeout(k);
      sched_.close_sample();
      const std::int64_t t0 = dds::monotonic_ns();
      const SimStatus st = stepper_.advance(u_, stepper_.period_s());
      sched_.add_physics_ns(dds::monotonic_ns() - t0);
      if (!st.ok()) return solver_failed(st);
      sched_.complete_tick(dds::monotonic_ns());
      after_tick();
    }
    return kExitOk;
  }

  int lockstep_timeout(std::uint64_t k) {
    const auto missing = sched_.missing_joints();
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
    sched_.start(dds::monotonic_ns());
    while (!sched_.done()) {
      const std::uint64_t next = sched_.next_tick();
      sleep_until_ns(sched_.tick_start_ns(next));
      rebuild_if_frozen();
      const std::int64_t woke = dds::monotonic_ns();
      const std::uint64_t k = sched_.begin_tick(woke);
      trace_.record_tick_timing(k, sched_.tick_start_ns(k), woke);
      if (shutdown.requested()) return kExitInterrupted;
      sample_.begin();
      publish_states(k);
      TickState state = TickState::kWaiting;
      if (!collect(shutdown, state)) return kExitSolver;
      sched_.close_sample();
      const std::int64_t t0 = dds::monotonic_ns();
      const SimStatus st = sample_.finish();
      sched_.add_physics_ns(dds::monotonic_ns() - t0);
      if (!st.ok()) return solver_failed(st);
      sched_.complete_tick(dds::monotonic_ns());
      after_tick();
      if (shutdown.requested()) return kExitInterrupted;
    }
    return kExitOk;
  }

  /// The final status, the trace (if asked for) and the JSON summary on stdout.
  void finish(int rc) {
    if (rc == kExitInterrupted)
      log_.warn("interrupted by signal after %llu ticks",
                static_cast<unsigned long long>(sched_.counters().ticks_done));
    mailbox_.post(sched_, false);
    retire_status_publisher();
    PlantRunInfo info = run_info(rc);
    if (!o_.trace.empty()) {
      try {
        trace_.write(o_.trace);
        info.trace_path = o_.trace;
      } catch (const std::exception& e) {
        log_.error("%s", e.what());
      }
    }
    std::cout << plant_summary(info, sched_, trace_.trace()).dump() << std::endl;
  }

  /// The run's facts beyond the scheduler and the trace, for plant_summary().
  PlantRunInfo run_info(int rc) {
    PlantRunInfo r;
    r.exit_code = rc;
    r.wall_s = wall_s_;
    r.period_s = stepper_.period_s();
    r.session_id = session_;
    r.participant_rebuilds = rebuilds_;
    r.watchdog_ms = o_.watchdog_ms;
    r.safe_law = o_.safe_law;
    r.qos_profile = dds_->participant.profile();
    r.qos_variant = dds_->participant.qos_variant();
    r.realtime = rt_.items;
    r.status_write_ns = status_write_ns_;
    if (o_.node.impairment.active())  // (of the last participant, after a rebuild)
      r.impairment = command_impairment(o_.node.impairment, dds_->commands);
    const auto s = stepper_.simulator().stats();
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
  TickScheduler sched_;
  std::uint64_t session_;
  dds::StatusBoard board_;  // the latest AgentStatus per joint
  PlantStepper stepper_;
  SampleIntegrator sample_;  // realtime: splits each sample at the command arrivals
  Eigen::VectorXd u_;        // lockstep: the voltages held over the sample
  TraceRecorder trace_;
  StatusMailbox mailbox_;  // loop thread -> status thread, lock-free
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
