#include "jointnet/runtime/designer_node.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "jointnet/designer/design.hpp"
#include "jointnet/designer/gains_file.hpp"
#include "jointnet/plant/errors.hpp"
#include "jointnet/plant/robot_model.hpp"

namespace jointnet::runtime {

namespace {

using Clock = std::chrono::steady_clock;

void say(bool quiet, const std::string& text) {
  if (!quiet) std::fprintf(stderr, "[jointnet-designer] %s\n", text.c_str());
}

designer::GainSet gains_for(const DesignerNodeOptions& o, const plant::RobotModel& robot) {
  const int n = robot.num_joints();
  if (!o.gains_file.empty()) {
    designer::GainSet g = designer::load_gains_yaml(o.gains_file, n);
    if (std::abs(g.period_s - robot.sample_period_s()) > 1e-12 * robot.sample_period_s())
      throw plant::ConfigError(o.gains_file + ": period_s = " + std::to_string(g.period_s) +
                               " but robot " + o.robot + " samples at " +
                               std::to_string(robot.sample_period_s()) + " s");
    say(o.quiet, "loaded " + std::to_string(n) + " joints' gains from " + o.gains_file);
    return g;
  }
  const auto weights = designer::load_design_weights(o.robot, n);
  const auto model = designer::augmented_model_for(robot, weights);
  const auto t0 = Clock::now();
  const designer::Design d = designer::design_gains(model, designer::Structure::kDecentralized);
  designer::GainSet g = designer::gains_from_matrix(d.K);
  g.robot = robot.name();
  g.integrator_on = designer::to_string(weights.integrator);
  g.period_s = robot.sample_period_s();
  g.h2_cost = d.analysis.h2_cost;
  say(o.quiet, "designed decentralized gains in " +
                   std::to_string(std::chrono::duration<double>(Clock::now() - t0).count()) +
                   " s (H2 cost " + std::to_string(d.analysis.h2_cost) + ", " +
                   std::to_string(d.analysis.cost_ratio) + " x LQR)");
  if (!o.write_gains.empty()) {
    designer::write_gains_yaml(o.write_gains, g);
    say(o.quiet, "wrote " + o.write_gains);
  }
  return g;
}

}  // namespace

int run_designer_node(const DesignerNodeOptions& o, dds::Notifier& wake,
                      const dds::ShutdownSignal& shutdown) {
  if (o.version == 0) throw plant::ConfigError("--version 0: gains versions start at 1");
  if (!std::isfinite(o.feedforward))
    throw plant::ConfigError("--feedforward: expected a finite number");
  const auto robot = plant::RobotModel::load(o.robot);
  const int n = robot.num_joints();
  const designer::GainSet set = gains_for(o, robot);
  if (static_cast<int>(set.joints.size()) != n)
    throw plant::ConfigError("gains for " + std::to_string(set.joints.size()) + " joints, robot " +
                             o.robot + " has " + std::to_string(n));

  dds::Participant participant(
      {"jointnet-designer", dds::resolve_domain(o.domain), o.qos_file, o.profile});
  dds::JointWriters<dds::GainsTopic> writer(participant, n);  // jointnet/j<i>/gains
  dds::JointReaders<dds::StatusTopic> status(participant, n, &wake);  // jointnet/j<i>/status
  for (int i = 0; i < n; ++i) {
    const designer::JointGains& j = set.joints[static_cast<std::size_t>(i)];
    dds::GainsSample s;
    s.joint_id = static_cast<std::uint16_t>(i + 1);
    s.version = o.version;
    const auto k = j.as_array();
    s.k.assign(k.begin(), k.end());
    s.feedforward = o.feedforward;
    s.voltage_limit_v = robot.joint(i).voltage_limit;
    s.activation_tick = o.activation_tick;
    s.mode = dds::GainsMode::kActivate;
    s.integrate_link_position = set.integrator_on == "link_position";
    s.bumpless = true;
    if (!writer.write(s))
      throw std::runtime_error("DDS refused the gains sample of joint " + std::to_string(i + 1));
  }
  say(o.quiet, "published gains v" + std::to_string(o.version) + " for joints 1.." +
                   std::to_string(n) + " on domain " + std::to_string(participant.domain()) +
                   " (TRANSIENT_LOCAL: late agents get them too)");

  std::vector<bool> acked(static_cast<std::size_t>(n), false);
  int acks = 0;
  const bool until_ack = o.exit_after_ack_ms > 0;
  const auto deadline =
      Clock::now() + std::chrono::milliseconds(until_ack ? o.exit_after_ack_ms : 0);
  dds::Received<dds::StatusSample> st;
  while (!shutdown.requested()) {
    const std::uint64_t seen = wake.generation();
    std::uint16_t topic_joint = 0;
    while (status.take(st, &topic_joint)) {
      const int i = st.value.joint_id - 1;
      if (st.value.joint_id != topic_joint) continue;  // not that joint's own status
      const bool active = st.value.active_version == o.version;
      if (active && !acked[static_cast<std::size_t>(i)]) {
        acked[static_cast<std::size_t>(i)] = true;
        ++acks;
        say(o.quiet, "joint " + std::to_string(i + 1) + " runs gains v" +
                         std::to_string(o.version) + " (" + std::to_string(acks) + "/" +
                         std::to_string(n) + ")");
      }
      if (st.value.health == dds::AgentHealth::kFault && !st.value.message.empty())
        say(false, "joint " + std::to_string(i + 1) + " reports a fault: " + st.value.message);
    }
    if (until_ack && acks == n) return 0;
    if (until_ack && Clock::now() >= deadline) {
      std::string missing;
      for (int i = 0; i < n; ++i)
        if (!acked[static_cast<std::size_t>(i)])
          missing += (missing.empty() ? "" : ", ") + std::to_string(i + 1);
      say(false, "error: after " + std::to_string(o.exit_after_ack_ms) +
                     " ms no agent status with gains v" + std::to_string(o.version) +
                     " active from joint(s) " + missing);
      return 2;
    }
    wake.wait_until(seen, until_ack ? deadline : Clock::now() + std::chrono::seconds(1));
  }
  say(o.quiet, "stopping on signal " + std::to_string(shutdown.signal()));
  return 0;
}

}  // namespace jointnet::runtime
