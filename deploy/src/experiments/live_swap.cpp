#include "jointnet/deploy/experiments/live_swap.hpp"

#include <algorithm>
#include <chrono>
#include <thread>

#include "jointnet/deploy/experiments/swap.hpp"
#include "jointnet/designer/design.hpp"
#include "jointnet/designer/swap/checks.hpp"
#include "jointnet/designer/swap/client.hpp"
#include "jointnet/plant/robot_model.hpp"

namespace jointnet::deploy {
namespace {

namespace jd = jointnet::designer;

dds::SwapRequestSample request_for(const LiveSwapOptions& o, int n, const std::vector<double>& k,
                                   const jd::SwapBounds& bounds, std::int64_t start_ns) {
  dds::SwapRequestSample req;
  req.request_id = jd::new_swap_request_id();
  req.num_joints = static_cast<std::uint16_t>(n);
  req.k = k;
  if (!o.bounds.empty()) req.bounds.assign(bounds.max_abs.begin(), bounds.max_abs.end());
  req.bumpless = !o.no_bumpless;
  req.force = o.force;
  req.lead_ticks = o.lead_ticks;
  req.activation_tick = o.activation_tick;
  req.stage_timeout_ms = o.stage_timeout_ms;
  req.client_start_ns = start_ns;
  return req;
}

/// The two sets of the swaps (the second empty unless alternating), checked locally.
struct Sets {
  std::vector<double> k, k_alt;
  jd::SwapBounds bounds;
};

}  // namespace

LiveSwapResult run_live_swap(
    const LiveSwapOptions& o, std::int64_t start_ns,
    const std::function<void(const LiveSwapAttempt&, const LiveSwapResult&)>& on_attempt) {
  if (o.source.gains_file.empty() && o.source.weights_file.empty() && o.source.set.empty() &&
      o.source.design.is_default())
    throw ConfigError(
        "give the new gains with --gains FILE, --weights FILE, --set KEY=VALUES or --method "
        "structured-h2");
  if (o.repeat > 1 && o.alternate_with.empty())
    throw ConfigError("--repeat " + std::to_string(o.repeat) + " needs --alternate-with FILE");
  const auto robot = plant::RobotModel::load(o.robot);
  const int n = robot.num_joints();
  LiveSwapResult result;
  // 1. The new set (a design forks CSDP: before any DDS thread exists).
  const jd::GainSet set = jd::gain_set_for(robot, o.robot, o.source);
  if (!o.gains_out.empty()) jd::write_gains_yaml(o.gains_out, set);
  Sets sets{
      jd::flatten(set), {}, o.bounds.empty() ? jd::SwapBounds{} : jd::parse_swap_bounds(o.bounds)};
  // 2. Local checks: shape, values, bounds and the new closed loop on the designer's linear
  //    model. The designer node checks again, with the running set for the one-joint-late sets.
  const auto model = jd::augmented_model_for(robot, jd::load_design_weights(o.robot, n));
  result.loaded_ns = dds::monotonic_ns();
  const jd::SwapCheck check = jd::check_swap(model, sets.k, {}, sets.bounds, o.force);
  result.checked_ns = dds::monotonic_ns();
  result.check_message = check.message;
  if (!check.accepted) {
    result.refusal = "refused: " + check.message;
    result.exit_code = ExitCode::kSwapRefused;
    return result;
  }
  if (!o.alternate_with.empty()) {
    sets.k_alt = jd::flatten(jd::gain_set_for(robot, o.robot, {o.alternate_with, "", ""}));
    const jd::SwapCheck c2 = jd::check_swap(model, sets.k_alt, {}, sets.bounds, o.force);
    if (!c2.accepted) {
      result.refusal = "--alternate-with " + o.alternate_with + ": refused: " + c2.message;
      result.exit_code = ExitCode::kSwapRefused;
      return result;
    }
  }
  // 3. The requests (one, or `repeat` alternating with the second set, on one participant).
  // The swap client's profile (found by the designer node's announcements; see the QoS file),
  // unless --profile names another; jointnet_default if the QoS file lacks it.
  dds::ParticipantOptions po = o.node.participant("jointnet-swap", jd::kSwapClientProfile);
  if (o.node.profile.empty()) po.fallback_profile = dds::kDefaultParticipantProfile;
  dds::Participant participant(po);
  result.participant_ns = dds::monotonic_ns();
  jd::SwapClient client(participant);
  for (int i = 0; i < o.repeat; ++i) {
    LiveSwapAttempt a;
    a.index = i;
    a.start_ns = i == 0 ? start_ns : dds::monotonic_ns();
    a.reply =
        client.request(request_for(o, n, i % 2 == 0 ? sets.k : sets.k_alt, sets.bounds, a.start_ns),
                       std::chrono::milliseconds(o.discovery_timeout_ms),
                       std::chrono::milliseconds(o.timeout_ms), &a.send_ns);
    a.reply_ns = dds::monotonic_ns();
    if (i == 0) {
      const jd::SwapDiscovery d = client.discovery();
      result.designer_pdp_ns = d.designer_participant_ns;
      result.request_matched_ns = d.request_matched_ns;
      result.reply_matched_ns = d.reply_matched_ns;
    }
    result.exit_code = std::max(result.exit_code, swap_exit_code(a.reply.outcome),
                                [](ExitCode x, ExitCode y) { return to_int(x) < to_int(y); });
    result.attempts.push_back(a);
    if (on_attempt) on_attempt(a, result);
    if (i + 1 < o.repeat) std::this_thread::sleep_for(std::chrono::milliseconds(o.interval_ms));
  }
  return result;
}

std::string swap_result_line(const LiveSwapAttempt& a, const LiveSwapResult& r) {
  std::string s = "swap_result outcome=" + std::string(dds::to_string(a.reply.outcome)) +
                  " version=" + std::to_string(a.reply.version) +
                  " activation_tick=" + std::to_string(a.reply.activation_tick) +
                  " start_ns=" + std::to_string(a.start_ns);
  if (a.index == 0)
    s += " loaded_ns=" + std::to_string(r.loaded_ns) +
         " checked_ns=" + std::to_string(r.checked_ns) +
         " participant_ns=" + std::to_string(r.participant_ns) +
         " designer_pdp_ns=" + std::to_string(r.designer_pdp_ns) +
         " request_matched_ns=" + std::to_string(r.request_matched_ns) +
         " reply_matched_ns=" + std::to_string(r.reply_matched_ns);
  return s + " send_ns=" + std::to_string(a.send_ns) +
         " commit_ns=" + std::to_string(a.reply.commit_ns) +
         " reply_ns=" + std::to_string(a.reply_ns);
}

}  // namespace jointnet::deploy
