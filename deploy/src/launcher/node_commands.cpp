#include "jointnet/deploy/launcher/node_commands.hpp"

#include <cmath>
#include <stdexcept>

#include "jointnet/dds/impairment.hpp"
#include "jointnet/error.hpp"
#include "jointnet/text.hpp"

namespace jointnet::deploy {
namespace {

void append(std::vector<std::string>& to, const std::vector<std::string>& more) {
  to.insert(to.end(), more.begin(), more.end());
}

/// `argv` where the node runs (LaunchOptions::node_command), if anywhere else than here.
std::vector<std::string> placed(const LaunchOptions& o, const std::string& node,
                                std::vector<std::string> argv) {
  if (!o.node_command) return argv;
  return o.node_command(node, std::move(argv));
}

void check_impairment(const std::string& spec, const std::string& option) {
  if (spec.empty()) return;
  dds::parse_impairment(spec, option);
}

/// --on-fault continue and fault injection need realtime; fault injection needs continue.
void check_fault_options(const LaunchOptions& o) {
  const bool lockstep = o.mode == "lockstep";
  if (lockstep && o.on_fault == OnFault::kContinue)
    throw ConfigError(
        "--on-fault continue needs --mode realtime: the lockstep plant waits for every joint's "
        "command, so a run without one of its agents cannot go on");
  const bool injected = !o.kill_agents.empty() || !o.restart_agents.empty();
  if (!injected) return;
  const char* option = o.kill_agents.empty() ? "--restart-agent" : "--kill-agent";
  if (lockstep)
    throw ConfigError(std::string(option) +
                      " needs --mode realtime (in lockstep the run stops "
                      "at the first missing command)");
  if (o.on_fault == OnFault::kStop)
    throw ConfigError(std::string(option) +
                      " needs --on-fault continue (with --on-fault stop "
                      "the run ends at the injected fault)");
}

}  // namespace

bool processes_once(const LaunchOptions& o, bool has_hooks) {
  const bool fits = o.mode == "lockstep" && o.kill_agents.empty() && o.restart_agents.empty() &&
                    !o.node_command && !has_hooks;
  if (o.processes == "per-phase") return false;
  if (o.processes == "once") {
    if (!fits)
      throw ConfigError(
          "--processes once: only for a lockstep run without fault injection (--kill-agent, "
          "--restart-agent), a deployment (--deploy) or a live swap (--swap-at); this run has " +
          std::string(o.mode != "lockstep"                                  ? "--mode " + o.mode
                      : !o.kill_agents.empty() || !o.restart_agents.empty() ? "fault injection"
                      : o.node_command                                      ? "a deployment"
                                       : "a live swap or another per-phase hook"));
    return true;
  }
  if (o.processes != "auto")
    throw ConfigError("--processes '" + o.processes + "': expected auto, once or per-phase");
  return fits;
}

void validate(const LaunchOptions& o) {
  if (o.mode != "lockstep" && o.mode != "realtime")
    throw ConfigError("--mode '" + o.mode + "' must be lockstep or realtime");
  if (!std::isfinite(o.feedforward)) throw ConfigError("--feedforward must be finite");
  if (o.setup_timeout_s <= 0)
    throw ConfigError("--setup-timeout " + std::to_string(o.setup_timeout_s) + " must be > 0 s");
  if (o.lockstep_timeout_ms <= 0)
    throw ConfigError("--lockstep-timeout-ms " + std::to_string(o.lockstep_timeout_ms) +
                      " must be > 0 ms");
  check_impairment(o.impair_agents, "--impair-agents");
  check_impairment(o.impair_plant, "--impair-plant");
  node::check_realtime_options(o.nodes.realtime);
  check_fault_options(o);
  processes_once(o, false);  // throws naming --processes when the run cannot have it
}

OnFault parse_on_fault(const std::string& text, const std::string& option) {
  if (text == "continue") return OnFault::kContinue;
  if (text == "stop") return OnFault::kStop;
  throw ConfigError(option + " '" + text + "': expected continue or stop");
}

AgentEvent parse_agent_event(const std::string& text, const std::string& option) {
  const std::string bad = option + " '" + text + "': expected JOINT@SECONDS, e.g. 2@4.0 (";
  const auto at = text.find('@');
  if (at == std::string::npos || at == 0 || at + 1 == text.size())
    throw ConfigError(bad + "no '@' between a joint and a time)");
  AgentEvent e;
  const std::string joint = text.substr(0, at), when = text.substr(at + 1);
  std::size_t used = 0;
  try {
    const long j = std::stol(joint, &used);
    if (used != joint.size() || j < 1 || j > 65535) throw std::invalid_argument(joint);
    e.joint = static_cast<int>(j);
  } catch (const std::exception&) {
    throw ConfigError(bad + "joint '" + joint + "' is not an integer >= 1)");
  }
  try {
    e.at_s = std::stod(when, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != when.size() || !std::isfinite(e.at_s) || e.at_s < 0.0)
    throw ConfigError(bad + "time '" + when + "' is not a finite number of seconds >= 0)");
  return e;
}

void validate_fault_joints(const LaunchOptions& o, int num_joints) {
  const auto check = [num_joints](const std::vector<AgentEvent>& events, const char* option) {
    for (const AgentEvent& e : events)
      if (e.joint > num_joints)
        throw ConfigError(std::string(option) + " " + std::to_string(e.joint) + "@" +
                          format_number(e.at_s) + ": joint " + std::to_string(e.joint) +
                          " is not a joint of this robot (1.." + std::to_string(num_joints) + ")");
  };
  check(o.kill_agents, "--kill-agent");
  check(o.restart_agents, "--restart-agent");
}

OnFault on_fault_policy(const LaunchOptions& o) noexcept {
  if (o.on_fault != OnFault::kDefault) return o.on_fault;
  return o.mode == "realtime" ? OnFault::kContinue : OnFault::kStop;
}

node::NodeOptions agent_node_options(const LaunchOptions& o, int domain) {
  node::NodeOptions n = o.nodes;
  n.domain = domain;
  n.impair = o.impair_agents;
  n.quiet = false;
  return n;
}

node::NodeOptions plant_node_options(const LaunchOptions& o, int domain) {
  node::NodeOptions n = o.nodes;
  n.domain = domain;
  n.impair = o.impair_plant;
  n.quiet = true;  // its summary goes to stdout (phases/<tag>.plant.json), warnings to the log
  return n;
}

node::NodeOptions designer_node_options(const LaunchOptions& o, int domain) {
  node::NodeOptions n;
  n.domain = domain;
  n.qos_file = o.nodes.qos_file;
  n.profile = o.nodes.profile;
  n.secure = o.nodes.secure;  // DDS-Security: each node uses its own identity of the directory
  return n;
}

std::vector<std::string> agent_command(const std::filesystem::path& exe, const LaunchOptions& o,
                                       int domain, int joint) {
  std::vector<std::string> argv{exe.string(), "--joint", std::to_string(joint)};
  append(argv, agent_node_options(o, domain).to_args());
  append(argv, o.agent_args);
  if (o.agent_args_for) append(argv, o.agent_args_for(joint));
  return placed(o, "agent" + std::to_string(joint), std::move(argv));
}

std::vector<std::string> designer_command(const std::filesystem::path& exe, const LaunchOptions& o,
                                          int domain, const std::filesystem::path& gains) {
  std::vector<std::string> argv{exe.string(), "--robot", o.robot, "--gains", gains.string()};
  if (o.feedforward != 0.0) argv.insert(argv.end(), {"--feedforward", exact_number(o.feedforward)});
  append(argv, designer_node_options(o, domain).to_args());
  append(argv, o.designer_args);
  return placed(o, "designer", std::move(argv));
}

std::vector<std::string> plant_command(const std::filesystem::path& exe, const LaunchOptions& o,
                                       int domain, double duration_s,
                                       const std::filesystem::path& trace) {
  std::vector<std::string> argv{exe.string(),
                                "--mode",
                                o.mode,
                                "--duration",
                                exact_number(duration_s),
                                "--robot",
                                o.robot,
                                "--trace",
                                trace.string(),
                                "--require-gains",
                                "--lockstep-timeout-ms",
                                std::to_string(o.lockstep_timeout_ms)};
  if (o.ideal_sensors) argv.emplace_back("--ideal-sensors");
  append(argv, plant_node_options(o, domain).to_args());
  append(argv, o.plant_args);
  return placed(o, "plant", std::move(argv));
}

}  // namespace jointnet::deploy
