// The agent node: the DDS shell around an AgentIntake (intake.hpp decides what is accepted).
// Listeners (in jointnet::dds::Reader) only copy samples into value types and wake `wake`; this
// thread drains the readers into the intake and writes the commands and statuses it returns.
// The loop's path skips that hand-off: a state is handed to the intake in the DDS thread that
// delivers it (a ReaderHook), which writes the command there (--compute-in listener, the
// default). One mutex keeps the intake and the writers to one thread at a time.
// Every reader but the commit's is on this joint's own topics (jointnet/j<i>/...).
#include "agent_node.hpp"

#include <algorithm>
#include <chrono>
#include <memory>
#include <mutex>

#include "intake.hpp"
#include "jointnet/node/freeze.hpp"
#include "jointnet/node/log.hpp"

namespace jointnet::agents {

namespace {

class AgentNode final : private dds::ReaderHook<dds::StateSample> {
 public:
  AgentNode(const AgentOptions& o, dds::Notifier& wake)
      : o_(o),
        log_("jointnet-agent " + std::to_string(o.joint), o.node.log_level()),
        wake_(wake),
        dds_(std::make_unique<Shell>(o, wake)),
        intake_(
            {o.joint, std::int64_t{o.status_period_ms} * 1'000'000, dds_->states.topic_name()}) {
    hook_states();
    const Shell& d = *dds_;
    log_.info(
        "started: domain %d, profile %s, QoS %s; subscribes to %s, %s, %s and %s; publishes "
        "%s, %s",
        d.participant.domain(), d.participant.profile().c_str(),
        d.participant.qos_file().string().c_str(), d.states.topic_name().c_str(),
        d.gains.topic_name().c_str(), d.references.topic_name().c_str(),
        d.commits.topic_name().c_str(), d.commands.topic_name().c_str(),
        d.status.topic_name().c_str());
    log_.info("%s", d.participant.event_thread().describe().c_str());
    if (o.node.impairment.active())
      log_.info("impairment %s (seed %llu) on:%s%s%s%s", dds::describe(o.node.impairment).c_str(),
                static_cast<unsigned long long>(o.node.impairment.seed),
                d.states.impaired() ? " state" : "", d.gains.impaired() ? " gains" : "",
                d.references.impaired() ? " reference" : "", d.commits.impaired() ? " commit" : "");
  }

  /// The DDS side goes first, while the intake its listeners hand states to still exists.
  ~AgentNode() {
    std::unique_ptr<Shell> old;
    if (dds_) dds_->states.set_hook(nullptr);
    {
      std::lock_guard lock(mutex_);  // a listener inside the hook finishes first
      old = std::move(dds_);
    }
  }
  AgentNode(const AgentNode&) = delete;
  AgentNode& operator=(const AgentNode&) = delete;

  int run(const node::ShutdownSignal& shutdown) {
    std::int64_t last_loop_ns = dds::monotonic_ns();
    while (!shutdown.requested()) {
      const std::uint64_t seen = wake_.generation();
      last_loop_ns = rebuild_if_frozen(last_loop_ns);
      std::int64_t next_status_ns = 0;
      {
        std::lock_guard lock(mutex_);
        drain();
        publish_status_if_due();
        next_status_ns = intake_.next_status_ns();
      }
      // Woken at least 4 times per lease: a longer gap between two turns is a frozen process.
      const std::int64_t now = dds::monotonic_ns();
      std::int64_t wait_ns = next_status_ns - now;
      if (const std::int64_t lease = dds_->participant.lease_ns(); lease > 0)
        wait_ns = std::min(wait_ns, lease / 4);
      wake_.wait_until(seen, std::chrono::steady_clock::now() + std::chrono::nanoseconds(wait_ns));
    }
    dds_->states.set_hook(nullptr);
    dds::StatusSample last;
    {
      std::lock_guard lock(mutex_);
      intake_.stop();
      last = intake_.publish_status(dds::monotonic_ns());
      dds_->status.write(last);
    }
    // Delivered before the participant goes: the launcher waits for every agent's "stopping".
    // (Without the mutex: a listener still inside the hook must not hold up the acknowledgement.)
    dds_->status.wait_for_acknowledgments(std::chrono::milliseconds(500));
    log_.info("stopping on signal %d after %llu ticks", shutdown.signal(),
              static_cast<unsigned long long>(last.commands_published));
    return 0;
  }

 private:
  /// The node's DDS side: re-created whole after a freeze (rebuild_if_frozen); the controller and
  /// its counters (intake_) outlive it.
  struct Shell {
    Shell(const AgentOptions& o, dds::Notifier& wake)
        : participant(o.node.participant("jointnet-agent-" + std::to_string(o.joint))),
          states(participant, dds::JointTopic{o.joint}, &wake),
          gains(participant, dds::JointTopic{o.joint}, &wake),
          references(participant, dds::JointTopic{o.joint}, &wake),
          commits(participant, &wake),
          commands(participant, dds::JointTopic{o.joint}),
          status(participant, dds::JointTopic{o.joint}) {}
    dds::Participant participant;
    dds::Reader<dds::StateTopic> states;
    dds::Reader<dds::GainsTopic> gains;
    dds::Reader<dds::ReferenceTopic> references;
    dds::Reader<dds::GainsCommitTopic> commits;
    dds::Writer<dds::CommandTopic> commands;
    dds::Writer<dds::StatusTopic> status;
  };

  /// After a freeze longer than the participant lease (jointnet/node/freeze.hpp; seen here: the
  /// plant never heard this agent again) the DDS side is re-created. The controller's state is
  /// kept; the drive, in its safe law by then, is taken over at its applied voltage
  /// (AgentIntake's take-over). Returns the time of this turn.
  std::int64_t rebuild_if_frozen(std::int64_t last_loop_ns) {
    const std::int64_t now = dds::monotonic_ns();
    if (!node::frozen_past_lease(now - last_loop_ns, dds_->participant.lease_ns(), log_))
      return now;
    dds_->states.set_hook(nullptr);
    std::unique_lock lock(mutex_);  // no listener is inside the hook after this
    miss_base_ += dds_->states.health().deadline_misses;  // the count runs on across shells
    std::unique_ptr<Shell> old = std::move(dds_);
    lock.unlock();  // a listener blocked on the mutex must not hold up the readers' deletion
    old.reset();    // the old participant leaves first (its peers drop what they still hold)
    lock.lock();
    dds_ = std::make_unique<Shell>(o_, wake_);
    hook_states();
    ++rebuilds_;
    log_.info("DDS participant re-created (%llu so far); waiting for the plant's next state",
              static_cast<unsigned long long>(rebuilds_));
    return dds::monotonic_ns();
  }

  void hook_states() {
    if (o_.compute_in_listener) dds_->states.set_hook(this);
  }

  /// In the DDS thread that delivers a state (--compute-in listener): the gains, commits and
  /// references that came before it, then the state itself, as drain() would do them.
  dds::Delivery on_sample(dds::Received<dds::StateSample>& sample) noexcept override {
    std::lock_guard lock(mutex_);
    if (!dds_) return dds::Delivery::kQueueAndWake;  // between two shells: the node's thread
    drain_inputs(*dds_);
    state_in_ = sample;
    on_state();
    publish_status_if_due();  // a change the state made (an activation) is not held back
    return dds::Delivery::kConsumed;
  }

  /// Gains, commits and references before states: a state that arrived with them is computed
  /// with them. Called with mutex_ held.
  void drain_inputs(Shell& d) {
    while (d.gains.take(gains_in_)) log(intake_.on_gains(gains_in_.value));
    while (d.commits.take(commit_in_)) log(intake_.on_commit(commit_in_.value));
    while (d.references.take(reference_in_)) log(intake_.on_reference(reference_in_.value));
  }

  /// The node's turn (mutex_ held): every queued input, then the states the listener queued
  /// (with --compute-in node, or before the hook was set), then the state deadline.
  void drain() {
    Shell& d = *dds_;
    drain_inputs(d);
    while (d.states.take(state_in_)) on_state();
    const dds::ReaderHealth h = d.states.health();
    const std::uint64_t misses = miss_base_ + h.deadline_misses;
    if (intake_.on_state_deadline_misses(misses))
      log_.warn_every(silent_log_, h.last_deadline_miss_ns,
                      "no state on %s within its deadline after tick %llu (the plant stopped or "
                      "stalls); %llu deadline misses so far",
                      d.states.topic_name().c_str(),
                      static_cast<unsigned long long>(intake_.last_tick()),
                      static_cast<unsigned long long>(misses));
  }

  /// The real-time path: no allocation, lock or unthrottled log line.
  void on_state() {
    IntakeAction a = intake_.on_state(state_in_.value, state_in_.receive_ns);
    if (a.command) {
      if (o_.test_delay_us > 0) {  // test hook: extra compute time, counted from the receipt
        const std::int64_t until = state_in_.receive_ns + std::int64_t{o_.test_delay_us} * 1000;
        while (dds::monotonic_ns() < until) {
        }
      }
      a.command->publish_ns = dds::monotonic_ns();
      dds_->commands.write(*a.command);
    } else if (a.event == IntakeEvent::kStaleTick) {
      log_.info_every(stale_log_, dds::monotonic_ns(),
                      "dropped a state of tick %llu: not above the last tick",
                      static_cast<unsigned long long>(a.tick));
    }
    log(a);
  }

  void log(const IntakeAction& a) const {
    if (a.note.empty()) return;
    if (a.warning)
      log_.warn("%s", a.note.c_str());
    else
      log_.info("%s", a.note.c_str());
  }

  void publish_status_if_due() {
    const std::int64_t now = dds::monotonic_ns();
    if (intake_.status_due(now)) dds_->status.write(intake_.publish_status(now));
  }

  AgentOptions o_;
  node::Logger log_;
  dds::Notifier& wake_;
  std::mutex mutex_;  // the intake, the writers and dds_ itself: node thread vs state listener
  std::unique_ptr<Shell> dds_;
  std::uint64_t rebuilds_ = 0;
  std::uint64_t miss_base_ = 0;  // state deadline misses of the shells before this one
  AgentIntake intake_;
  dds::Received<dds::StateSample> state_in_;  // reused: taking a sample allocates nothing
  dds::Received<dds::GainsSample> gains_in_;
  dds::Received<dds::GainsCommitSample> commit_in_;
  dds::Received<dds::ReferenceSample> reference_in_;
  node::RateLimit stale_log_, silent_log_;
};

}  // namespace

int run_agent(const AgentOptions& options, dds::Notifier& wake,
              const node::ShutdownSignal& shutdown) {
  const node::RealtimeReport rt = node::apply_realtime(options.node.realtime);
  if (!rt.items.empty()) {
    const node::Logger log("jointnet-agent " + std::to_string(options.joint),
                           options.node.log_level());
    if (rt.all_ok())
      log.info("%s", rt.describe().c_str());
    else
      log.warn("%s", rt.describe().c_str());
  }
  AgentNode agent(options, wake);
  return agent.run(shutdown);
}

}  // namespace jointnet::agents
