#include "designer_node.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <memory>
#include <optional>
#include <type_traits>
#include <variant>

#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gain_source.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/designer/swap/coordinator.hpp"
#include "jointnet/error.hpp"
#include "jointnet/node/freeze.hpp"
#include "jointnet/node/log.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "jointnet/text.hpp"

namespace jointnet::designer {

namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

/// The node's gain set: loaded from the gains file or designed now (before any DDS thread
/// exists: a design forks CSDP), and saved if asked.
GainSet initial_gains(const DesignerNodeOptions& o, const plant::RobotModel& robot,
                      const node::Logger& log) {
  const auto t0 = Clock::now();
  GainSet g = gain_set_for(robot, o.robot, {o.gains_file, "", "", o.design});
  const double s = std::chrono::duration<double>(Clock::now() - t0).count();
  if (o.gains_file.empty())
    log.info("designed decentralized gains (%s) in %s s (H2 cost %s)", o.design.describe().c_str(),
             format_number(s, 3).c_str(), format_number(g.h2_cost, 6).c_str());
  else
    log.info("loaded %zu joints' gains from %s", g.joints.size(), o.gains_file.c_str());
  if (static_cast<int>(g.joints.size()) != robot.num_joints())
    throw ConfigError("gains for " + std::to_string(g.joints.size()) + " joints, robot " + o.robot +
                      " has " + std::to_string(robot.num_joints()));
  if (!o.write_gains.empty()) {
    write_gains_yaml(o.write_gains, g);
    log.info("wrote %s", o.write_gains.c_str());
  }
  return g;
}

SwapCoordinatorConfig coordinator_config(const DesignerNodeOptions& o,
                                         const plant::RobotModel& robot, const GainSet& set) {
  SwapCoordinatorConfig c;
  c.num_joints = robot.num_joints();
  c.period_s = robot.sample_period_s();
  c.version = o.version;
  c.k = flatten(set);
  c.activation_tick = o.activation_tick;
  c.feedforward = o.feedforward;
  for (int i = 0; i < c.num_joints; ++i) c.voltage_limits_v.push_back(robot.joint(i).voltage_limit);
  c.integrate_link_position = set.integrator_on == "link_position";
  c.default_lead_ticks = o.default_lead_ticks;
  c.lead_margin = o.lead_margin;
  c.lead_floor_ticks = o.lead_floor_ticks;
  c.default_stage_timeout_ns = std::int64_t{o.default_stage_timeout_ms} * 1'000'000;
  c.confirm_timeout_ns = std::int64_t{o.confirm_timeout_ms} * 1'000'000;
  c.listen_ns = std::int64_t{o.listen_ms} * 1'000'000;
  return c;
}

/// The participant: --profile if given, else kCoordinatorProfile, falling back to the default
/// profile when the QoS file does not define it.
dds::ParticipantOptions participant_options(const DesignerNodeOptions& o) {
  dds::ParticipantOptions po = o.node.participant("jointnet-designer", kCoordinatorProfile);
  if (o.node.profile.empty()) po.fallback_profile = dds::kDefaultParticipantProfile;
  return po;
}

class DesignerNode {
 public:
  DesignerNode(const DesignerNodeOptions& o, AugmentedModel model, SwapCoordinatorConfig config,
               const node::Logger& log, dds::Notifier& wake)
      : o_(o),
        log_(log),
        wake_(wake),
        core_(std::move(model), std::move(config)),
        dds_(std::make_unique<Shell>(o, core_.statuses().joints(), wake)),
        last_gains_(static_cast<std::size_t>(core_.statuses().joints())) {}

  int run(const node::ShutdownSignal& shutdown) {
    shutdown_ = &shutdown;
    execute(core_.start(dds::monotonic_ns()));
    log_.info("designer on domain %d (profile %s), joints 1..%d; swap requests on %s",
              dds_->participant.domain(), dds_->participant.profile().c_str(),
              core_.statuses().joints(), dds_->requests.topic_name().c_str());
    const bool until_ack = o_.exit_after_ack_ms > 0;
    const auto ack_deadline = Clock::now() + std::chrono::milliseconds(o_.exit_after_ack_ms);
    std::int64_t last_loop_ns = dds::monotonic_ns();
    while (!shutdown.requested()) {
      const std::uint64_t seen = wake_.generation();
      last_loop_ns = rebuild_if_frozen(last_loop_ns);
      drain_status();
      drain_requests();
      drain_status();  // statuses that arrived while this thread was writing
      check_commit_ack();
      execute(core_.poll(dds::monotonic_ns()));
      if (until_ack && core_.initial_acknowledged() && !core_.busy()) return to_int(ExitCode::kOk);
      if (until_ack && !core_.initial_acknowledged() && Clock::now() >= ack_deadline) {
        log_.error("after %d ms no agent status with gains v%u active from joint(s) %s",
                   o_.exit_after_ack_ms, o_.version,
                   dds::StatusBoard::list(core_.initial_missing()).c_str());
        return to_int(ExitCode::kNotDiscovered);
      }
      flush_replies();
      // A commit's acknowledgement is polled finely: its time sizes the next swaps' lead.
      auto next = Clock::now() + (ack_pending_ ? 250us : core_.busy() ? 2ms : 1s);
      if (!pending_replies_.empty()) next = std::min(next, Clock::now() + kReplyPoll);
      if (until_ack && !core_.initial_acknowledged()) next = std::min(next, ack_deadline);
      // Woken at least 4 times per lease: a longer gap between two turns is a frozen process.
      if (const std::int64_t lease = dds_->participant.lease_ns(); lease > 0)
        next = std::min(next, Clock::now() + std::chrono::nanoseconds(lease / 4));
      wake_.wait_until(seen, next);
    }
    execute(core_.stop(dds::monotonic_ns()));
    flush_replies();     // those with a matched reader; the rest are dropped with the node
    if (ack_pending_) {  // the abort of a swap still staging: let it reach the agents
      dds_->commits.wait_for_acknowledgments(std::chrono::milliseconds(o_.commit_ack_timeout_ms));
      check_commit_ack(true);
    }
    log_.info("stopping on signal %d", shutdown.signal());
    return until_ack && !core_.initial_acknowledged() ? to_int(ExitCode::kInterrupted)
                                                      : to_int(ExitCode::kOk);
  }

 private:
  /// After a freeze longer than the participant lease (jointnet/node/freeze.hpp: the agents and
  /// clients dropped this designer and Fast DDS 2.9 would not match it again) the DDS side is
  /// re-created, as the agent's and the plant's are. The coordinator keeps its state; a commit
  /// still waiting for its acknowledgement is settled first (not acknowledged, as far as the old
  /// writer knows); the new shell writes each joint's last gains sample and the last commit again,
  /// so that an agent that (re)starts later gets them as it would have from the old writers.
  /// Returns the time of this turn.
  std::int64_t rebuild_if_frozen(std::int64_t last_loop_ns) {
    const std::int64_t now = dds::monotonic_ns();
    if (!node::frozen_past_lease(now - last_loop_ns, dds_->participant.lease_ns(), log_))
      return now;
    check_commit_ack(true);
    dds_.reset();  // the old participant leaves first (its peers drop what they still hold)
    dds_ = std::make_unique<Shell>(o_, core_.statuses().joints(), wake_);
    ++rebuilds_;
    std::size_t rewritten = 0;
    for (const auto& g : last_gains_)
      if (g && dds_->gains.write(*g)) ++rewritten;
    if (last_commit_ && !dds_->commits.write(*last_commit_))
      log_.warn("DDS refused the commit of v%u on the re-created participant",
                last_commit_->version);
    log_.info(
        "DDS participant re-created (%llu so far); wrote the last gains of %zu joint(s)%s again",
        static_cast<unsigned long long>(rebuilds_), rewritten,
        last_commit_ ? " and the last commit" : "");
    return dds::monotonic_ns();
  }

  void drain_status() {
    dds::Received<dds::StatusSample> st;
    std::uint16_t topic_joint = 0;
    while (dds_->status.take(st, &topic_joint))
      execute(core_.on_status(st.value, topic_joint, dds::monotonic_ns()));
  }

  void drain_requests() {
    dds::Received<dds::SwapRequestSample> in;
    // A flood of requests must not delay a stop.
    while (!stopping() && dds_->requests.take(in))
      execute(core_.on_request(in.value, dds::monotonic_ns()));
  }

  /// Runs the actions in order; the core's answers to a write (on_stage_written,
  /// on_commit_written) run before the rest.
  void execute(SwapActions actions) {
    std::deque<SwapAction> todo(std::make_move_iterator(actions.begin()),
                                std::make_move_iterator(actions.end()));
    while (!todo.empty()) {
      SwapAction a = std::move(todo.front());
      todo.pop_front();
      SwapActions next = std::visit([this](auto& x) { return perform(x); }, a);
      todo.insert(todo.begin(), std::make_move_iterator(next.begin()),
                  std::make_move_iterator(next.end()));
    }
  }

  SwapActions perform(const PublishGains& p) {
    const std::int64_t t0 = dds::monotonic_ns();
    for (const dds::GainsSample& s : p.samples) {
      if (!dds_->gains.write(s))
        throw Error(ExitCode::kError, "DDS refused the gains sample v" + std::to_string(s.version) +
                                          " of joint " + std::to_string(s.joint_id));
      if (s.joint_id >= 1 && s.joint_id <= last_gains_.size()) last_gains_[s.joint_id - 1u] = s;
    }
    // A reliable write blocks at most the gains_writer's max_blocking_time (the QoS file); the
    // stage timeout starts after the writes anyway.
    const std::int64_t t1 = dds::monotonic_ns();
    if (t1 - t0 > kSlowWriteNs)
      log_.warn("writing gains v%u took %lld ms (a reliable write blocked: a stopped agent?)",
                p.version, static_cast<long long>((t1 - t0) / 1'000'000));
    if (p.mode == dds::GainsMode::kActivate && !p.samples.empty())
      log_.info(
          "published gains v%u for joints 1..%zu (TRANSIENT_LOCAL: agents that join later "
          "get them too)",
          p.version, p.samples.size());
    return p.mode == dds::GainsMode::kStage ? core_.on_stage_written(t1) : SwapActions{};
  }

  /// Writes the commit (or abort) and returns: its acknowledgement is checked by the loop
  /// (check_commit_ack), so a stopped agent that never acknowledges does not block this thread
  /// (statuses and requests are still taken; the core answers requests busy meanwhile).
  SwapActions perform(const PublishCommit& p) {
    const std::int64_t t0 = dds::monotonic_ns();
    if (!dds_->commits.write(p.commit))
      throw Error(ExitCode::kError,
                  "DDS refused the gains commit of v" + std::to_string(p.commit.version));
    last_commit_ = p.commit;
    ack_written_ns_ = dds::monotonic_ns();
    if (ack_written_ns_ - t0 > kSlowWriteNs)
      log_.warn("writing the commit of v%u took %lld ms (a reliable write blocked)",
                p.commit.version, static_cast<long long>((ack_written_ns_ - t0) / 1'000'000));
    ack_deadline_ns_ = ack_written_ns_ + std::int64_t{o_.commit_ack_timeout_ms} * 1'000'000;
    ack_pending_ = true;
    wake_.notify();  // check it at once
    return {};
  }

  /// Tells the core about the commit written last once every agent acknowledged it, or its
  /// acknowledgement timeout passed (`final`: now, acknowledged or not).
  void check_commit_ack(bool final = false) {
    if (!ack_pending_) return;
    const bool acked = dds_->commits.wait_for_acknowledgments(std::chrono::milliseconds(0));
    const std::int64_t now = dds::monotonic_ns();
    if (!acked && !final && now < ack_deadline_ns_) return;
    ack_pending_ = false;
    execute(core_.on_commit_written(ack_written_ns_, acked, now));
  }

  SwapActions perform(const PublishStatus& p) {
    dds::DesignerStatusSample s = p.status;
    s.publish_ns = dds::monotonic_ns();
    if (s.published_versions.size() > kMaxListedVersions)  // the wire's bound: the newest
      s.published_versions.erase(s.published_versions.begin(),
                                 s.published_versions.end() - kMaxListedVersions);
    if (!dds_->own_status.write(s)) log_.warn("DDS refused the designer status");
    return {};
  }

  /// A one-shot client's reply reader may match just after its request arrives: a reply with no
  /// reader matched yet waits in a bounded queue (the loop writes it once one matches, or drops
  /// it after kReplyWaitNs), never on this thread, so a flood of requests from participants
  /// without a reply reader cannot stall the coordinator.
  SwapActions perform(const SendReply& r) {
    if (pending_replies_.empty() && dds_->replies.matched() > 0) {
      write_reply(r.reply);
      return {};
    }
    if (pending_replies_.size() >= kMaxPendingReplies) {  // the oldest goes: a flood, not a client
      log_.warn_every(reply_drops_, dds::monotonic_ns(),
                      "no swap reply reader matched: the reply to request %u is dropped (%zu "
                      "replies waiting)",
                      pending_replies_.front().reply.request_id, pending_replies_.size());
      pending_replies_.pop_front();
    }
    pending_replies_.push_back({r.reply, dds::monotonic_ns() + kReplyWaitNs});
    return {};
  }

  /// Writes the queued replies once a reply reader matched; drops those older than kReplyWaitNs.
  void flush_replies() {
    if (dds_->replies.matched() > 0) {
      for (const PendingReply& p : pending_replies_) write_reply(p.reply);
      pending_replies_.clear();
      return;
    }
    const std::int64_t now = dds::monotonic_ns();
    while (!pending_replies_.empty() && pending_replies_.front().deadline_ns <= now) {
      log_.warn_every(reply_drops_, now,
                      "no swap reply reader matched within %lld ms: the reply to request %u is "
                      "dropped",
                      static_cast<long long>(kReplyWaitNs / 1'000'000),
                      pending_replies_.front().reply.request_id);
      pending_replies_.pop_front();
    }
  }

  void write_reply(const dds::SwapReplySample& reply) {
    if (!dds_->replies.write(reply))
      log_.warn("DDS refused the reply to swap request %u", reply.request_id);
  }

  SwapActions perform(const LogLine& l) {
    switch (l.level) {
      case LogLine::Level::kInfo:
        log_.info("%s", l.text.c_str());
        break;
      case LogLine::Level::kWarn:
        log_.warn("%s", l.text.c_str());
        break;
      case LogLine::Level::kError:
        log_.error("%s", l.text.c_str());
        break;
    }
    return {};
  }

  bool stopping() const noexcept { return shutdown_ != nullptr && shutdown_->requested(); }

  const node::ShutdownSignal* shutdown_ = nullptr;  // set by run()
  const DesignerNodeOptions& o_;
  const node::Logger& log_;
  dds::Notifier& wake_;
  SwapCoordinator core_;
  /// The node's DDS side: re-created whole after a freeze (rebuild_if_frozen); the coordinator,
  /// its versions and the pending replies outlive it.
  struct Shell {
    Shell(const DesignerNodeOptions& o, int joints, dds::Notifier& wake)
        : participant(participant_options(o)),
          gains(participant, joints),          // jointnet/j<i>/gains
          status(participant, joints, &wake),  // jointnet/j<i>/status
          commits(participant),                // jointnet_gains_commit
          requests(participant, &wake),        // jointnet/swap/request
          replies(participant),                // jointnet/swap/reply
          own_status(participant) {}           // jointnet/designer/status
    dds::Participant participant;
    dds::JointWriters<dds::GainsTopic> gains;
    dds::JointReaders<dds::StatusTopic> status;
    dds::Writer<dds::GainsCommitTopic> commits;
    dds::Reader<dds::SwapRequestTopic> requests;
    dds::Writer<dds::SwapReplyTopic> replies;
    dds::Writer<dds::DesignerStatusTopic> own_status;
  };
  std::unique_ptr<Shell> dds_;
  /// What the TRANSIENT_LOCAL writers hold (KEEP_LAST 1): each joint's last gains sample and the
  /// last commit, written again by a re-created shell for the agents that join later.
  std::vector<std::optional<dds::GainsSample>> last_gains_;
  std::optional<dds::GainsCommitSample> last_commit_;
  std::uint64_t rebuilds_ = 0;
  struct PendingReply {
    dds::SwapReplySample reply;
    std::int64_t deadline_ns;  ///< dropped unless a reply reader matched by then
  };
  std::deque<PendingReply> pending_replies_;
  node::RateLimit reply_drops_;
  bool ack_pending_ = false;
  std::int64_t ack_written_ns_ = 0, ack_deadline_ns_ = 0;
  static constexpr std::int64_t kSlowWriteNs = 10'000'000;   ///< log writes slower than this
  static constexpr std::size_t kMaxListedVersions = 1024;    ///< DesignerStatus's bound
  static constexpr std::int64_t kReplyWaitNs = 500'000'000;  ///< a reply waits for a reader
  static constexpr std::size_t kMaxPendingReplies = 16;      ///< replies waiting at most
  static constexpr auto kReplyPoll = 2ms;  ///< the reply reader's match is polled this often
};

}  // namespace

int run_designer_node(const DesignerNodeOptions& o, dds::Notifier& wake,
                      const node::ShutdownSignal& shutdown) {
  if (o.version == 0) throw ConfigError("--version 0: gains versions start at 1");
  if (!std::isfinite(o.feedforward)) throw ConfigError("--feedforward: expected a finite number");
  const node::Logger log("jointnet-designer", o.node.log_level());
  const auto robot = plant::RobotModel::load(o.robot);
  const GainSet set = initial_gains(o, robot, log);
  AugmentedModel model =
      augmented_model_for(robot, load_design_weights(o.robot, robot.num_joints()));
  DesignerNode node(o, std::move(model), coordinator_config(o, robot, set), log, wake);
  return node.run(shutdown);
}

}  // namespace jointnet::designer
