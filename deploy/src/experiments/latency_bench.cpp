// `jointnet bench latency` (see latency_bench.hpp).
#include "jointnet/deploy/experiments/latency_bench.hpp"

#include <sys/utsname.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <thread>

#include "jointnet/deploy/analysis/format.hpp"
#include "jointnet/deploy/analysis/latency.hpp"
#include "jointnet/deploy/experiments/run.hpp"
#include "jointnet/deploy/launcher/launcher.hpp"
#include "jointnet/deploy/launcher/plot.hpp"
#include "jointnet/deploy/launcher/process.hpp"
#include "jointnet/deploy/launcher/progress.hpp"
#include "jointnet/error.hpp"
#include "jointnet/paths.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "jointnet/plant/simulator.hpp"
#include "jointnet/text.hpp"

namespace jointnet::deploy {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

std::string robot_path(const LatencyBenchOptions& o) {
  return o.robot.empty() ? default_robot_file().string() : o.robot;
}

bool realtime_requested(const node::RealtimeOptions& r) {
  return r.rt_priority > 0 || !r.cpus.empty() || r.mlockall;
}

/// The first line of /proc/cpuinfo's "model name", or "".
std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0 && line.find(':') != std::string::npos)
      return trim(line.substr(line.find(':') + 1));
  return "";
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

/// Runs jointnet-pingpong (both sides, the pong in a child process) with the run's profile,
/// variant and real-time settings, all on its command line; returns its JSON.
json run_pingpong(const LatencyBenchOptions& o, const QosChoice& q, int domain,
                  const node::RealtimeOptions& realtime, const std::string& tag) {
  const fs::path json_path = o.out / (tag + ".json");
  node::NodeOptions n;
  n.domain = domain;
  n.profile = q.profile;
  n.qos_variant = q.variant;
  n.realtime = realtime;
  n.secure = o.secure;
  std::vector<std::string> argv = {find_executable("jointnet-pingpong").string(),
                                   "--role",
                                   "both",
                                   "--count",
                                   std::to_string(o.pingpong_count),
                                   "--warmup",
                                   "500",
                                   "--json",
                                   json_path.string()};
  for (const auto& a : n.to_args()) argv.push_back(a);
  std::unique_ptr<ChildProcess> pong;  // on a deployment: the pong where agent 1 runs
  if (o.node_command) {
    std::vector<std::string> pong_argv = argv;
    pong_argv[2] = "pong";
    pong = std::make_unique<ChildProcess>("jointnet-pingpong pong",
                                          o.node_command("agent1", std::move(pong_argv)),
                                          o.out / "logs" / (tag + ".pong.log"));
    argv[2] = "ping";
    argv = o.node_command("plant", std::move(argv));
  }
  ChildProcess p("jointnet-pingpong", argv, o.out / "logs" / (tag + ".log"),
                 o.out / "logs" / (tag + ".out"));
  const auto rc = p.wait_for(std::chrono::seconds(120));
  if (!rc) {
    p.stop();
    throw Error(ExitCode::kError,
                "jointnet-pingpong did not finish within 120 s; log:\n" + p.log_tail());
  }
  if (*rc != 0)
    throw Error(ExitCode::kError, "jointnet-pingpong failed (status " + std::to_string(*rc) +
                                      "); log:\n" + p.log_tail());
  std::ifstream in(json_path);
  if (!in) throw Error(ExitCode::kError, "jointnet-pingpong wrote no " + json_path.string());
  return json::parse(in);
}

/// The run through the launcher: realtime, every node with the choice's profile and variant and
/// the real-time settings on its command line.
RunOptions system_run(const LatencyBenchOptions& o, const QosChoice& q, int domain,
                      const std::optional<std::pair<int, int>>& slow) {
  RunOptions a;
  a.launch.robot = robot_path(o);
  a.launch.mode = "realtime";
  a.launch.nodes.domain = domain;
  a.launch.nodes.profile = q.profile;
  a.launch.nodes.qos_variant = q.variant;
  a.launch.nodes.realtime = o.realtime;
  a.launch.node_command = o.node_command;
  a.launch.nodes.secure = o.secure;
  if (!o.integrator.empty())
    a.launch.plant_args.insert(a.launch.plant_args.end(), {"--integrator", o.integrator});
  if (slow)
    a.launch.agent_args_for = [s = *slow](int joint) -> std::vector<std::string> {
      if (joint == s.first) return {"--test-delay-us", std::to_string(s.second)};
      return {};
    };
  a.experiment = o.experiment;
  a.design = o.design;
  a.duration_s = o.duration_s;
  a.out = o.out;
  a.no_plots = true;  // the run's response plots are not the point here; ours come below
  a.quiet = o.quiet;
  a.print_summary = false;
  return a;
}

/// The agents' own counts, from their last AgentStatus of the phase.
std::vector<AgentCounts> agent_counts(const std::vector<dds::StatusSample>& status) {
  std::vector<AgentCounts> counts;
  for (const auto& s : status)
    counts.push_back({s.states_received, s.commands_published, s.last_tick});
  return counts;
}

json options_json(const LatencyBenchOptions& o, const QosChoice& q, int domain,
                  const std::optional<std::pair<int, int>>& slow) {
  json r;
  r["transport"] = o.transport;
  r["reliability"] = o.reliability;
  r["profile"] = q.profile;
  r["qos_variant"] = q.variant;
  r["secure"] = !o.secure.empty();
  r["duration_s"] = o.duration_s;
  r["experiment"] = o.experiment;
  r["domain"] = domain;
  r["requested_realtime"] = {{"rt_priority", o.realtime.rt_priority},
                             {"cpus", o.realtime.cpus},
                             {"mlockall", o.realtime.mlockall}};
  if (slow) r["slow_agent"] = {{"joint", slow->first}, {"delay_us", slow->second}};
  r["machine"] = machine_json();
  return r;
}

void add_floor_figures(json& r, const json& pingpong, const json& plain, const json& after,
                       double loop_p50) {
  r["pingpong"] = pingpong;
  r["pingpong_no_rt"] = plain;
  r["pingpong_after"] = after;
  const json floor = bracketed_floor(pingpong["rtt_us"], after["rtt_us"]);
  r["floor_p50_us"] = floor["p50"];
  r["loop_over_floor_p50"] = latency_ratio(loop_p50, floor);
  r["loop_over_floor_before_p50"] = latency_ratio(loop_p50, pingpong["rtt_us"]);
  r["loop_over_floor_after_p50"] = latency_ratio(loop_p50, after["rtt_us"]);
  r["target_loop_over_floor_p50"] = 1.3;
  r["target_met"] =
      r["loop_over_floor_p50"].is_number() && r["loop_over_floor_p50"].get<double>() <= 1.3;
  r["loop_over_floor_no_rt_p50"] = latency_ratio(loop_p50, plain["rtt_us"]);
}

std::vector<std::string> write_outputs(const LatencyBenchOptions& o, const json& r,
                                       const fs::path& json_path, const fs::path& trace) {
  {
    std::ofstream f(json_path);
    f << r.dump(2) << "\n";
    if (!f) throw Error(ExitCode::kError, "could not write " + json_path.string());
  }
  std::vector<std::string> plots;
  if (o.no_plots) return plots;
  const PlotRun p = run_plot_script(
      "plot_latency.py",
      {"--json", json_path.string(), "--trace", trace.string(), "--out", o.out.string()},
      o.out / "logs" / "plot_latency.log");
  if (!p.ok) Progress(o.quiet).warn(p.warning);
  for (const char* name : {"latency_hist.png", "latency_time.png", "tick_jitter.png"})
    if (fs::exists(o.out / name)) plots.push_back(name);
  return plots;
}

}  // namespace

QosChoice qos_choice(const std::string& transport, const std::string& reliability, bool secure) {
  if (reliability != "reliable" && reliability != "best-effort")
    throw ConfigError("--reliability '" + reliability + "' must be reliable or best-effort");
  const bool best_effort = reliability == "best-effort";
  // Secure: SHM data with UDP discovery (qos_choice's doc); the default profile has no SHM.
  const std::string shm = secure ? "shm_udp" : "shm_only";
  if (transport == "shm") return {shm, best_effort ? "best_effort" : "reliable"};
  if (transport == "udp") return {"udp_only", best_effort ? "best_effort" : "reliable"};
  if (transport == "datasharing")
    return {shm, best_effort ? "datasharing_best_effort" : "datasharing"};
  throw ConfigError("--transport '" + transport + "' must be shm, udp or datasharing");
}

std::pair<int, int> parse_slow_agent(const std::string& s, int n) {
  const auto colon = s.find(':');
  int joint = 0, delay = 0;
  try {
    if (colon == std::string::npos) throw ConfigError("no colon");
    std::size_t used = 0;
    joint = std::stoi(s.substr(0, colon), &used);
    if (used != colon) throw ConfigError("joint");
    const std::string d = s.substr(colon + 1);
    delay = std::stoi(d, &used);
    if (used != d.size()) throw ConfigError("delay");
  } catch (const std::exception&) {
    throw ConfigError("--slow-agent '" + s + "': expected JOINT:MICROSECONDS, e.g. 2:800");
  }
  if (joint < 1 || joint > n || delay < 0 || delay > 1000000)
    throw ConfigError("--slow-agent '" + s + "': joint must be 1.." + std::to_string(n) +
                      " and the delay 0..1000000 us");
  return {joint, delay};
}

void validate(const LatencyBenchOptions& o) {
  if (!std::isfinite(o.duration_s) || o.duration_s <= 0.0 || o.duration_s > 3600.0)
    throw ConfigError("--duration " + format_number(o.duration_s) +
                      ": expected a run length in (0, 3600] s");
  node::check_realtime_options(o.realtime);
  if (!o.slow_agent.empty()) parse_slow_agent(o.slow_agent, 65535);  // the joint: once n is known
  if (o.pingpong_count < 1)
    throw ConfigError("--pingpong-count " + std::to_string(o.pingpong_count) + " must be >= 1");
  qos_choice(o.transport, o.reliability);
  if (!o.integrator.empty()) plant::integrator_from_name(o.integrator, "--integrator");
  designer::check_design_choice(o.design);  // before the ping-pong floor runs
}

json machine_json() {
  json m;
  m["nproc"] = std::thread::hardware_concurrency();
  m["cpu_model"] = cpu_model();
  std::ifstream load("/proc/loadavg");
  double l1 = 0, l5 = 0, l15 = 0;
  load >> l1 >> l5 >> l15;
  m["loadavg"] = {l1, l5, l15};
  utsname u{};
  if (uname(&u) == 0) m["kernel"] = std::string(u.release);
  m["euid"] = geteuid();
  m["date_utc"] = utc_now();
  return m;
}

json plant_section(const json& ps) {
  const auto get = [&](const char* key, json fallback = json()) {
    return ps.is_object() ? ps.value(key, fallback) : fallback;
  };
  return {{"missed_commands", get("missed_commands")},
          {"missed_commands_per_joint", get("missed_commands_per_joint")},
          {"late_commands_applied", get("late_commands_applied")},
          {"tick_overruns", get("tick_overruns")},
          {"realtime", get("realtime", json::array())},
          {"qos", get("qos")},
          {"integrator", get("integrator")},  // what ran: {name, steps, rhs_evals, reinits}
          {"latency_us", get("latency_us")}};
}

json bracketed_floor(const json& before_rtt, const json& after_rtt) {
  const auto p50 = [](const json& rtt) {
    return rtt.is_object() && rtt.contains("p50") && rtt["p50"].is_number()
               ? rtt["p50"].get<double>()
               : NAN;
  };
  const double b = p50(before_rtt), a = p50(after_rtt);
  const double mean = std::isfinite(a) ? 0.5 * (a + b) : b;
  return {{"p50", std::isfinite(mean) ? json(mean) : json(nullptr)}};
}

json latency_ratio(double loop_p50_us, const json& rtt) {
  const double floor = rtt.is_object() && rtt.contains("p50") && rtt["p50"].is_number()
                           ? rtt["p50"].get<double>()
                           : NAN;
  const double ratio = loop_p50_us / floor;
  return std::isfinite(ratio) ? json(ratio) : json(nullptr);
}

LatencyBenchResult run_latency_bench(const LatencyBenchOptions& o) {
  validate(o);
  const int n = plant::RobotModel::load(robot_path(o)).num_joints();
  std::optional<std::pair<int, int>> slow;
  if (!o.slow_agent.empty()) slow = parse_slow_agent(o.slow_agent, n);
  QosChoice q = qos_choice(o.transport, o.reliability, !o.secure.empty());
  if (!o.deploy_profile.empty()) q.profile = o.deploy_profile;
  const int domain = pick_domain(o.domain);
  fs::create_directories(o.out / "logs");

  // 1. The floor, in the same run, same profile / variant / types / real-time settings. With
  // real-time settings also without them: on some machines SCHED_FIFO itself changes the
  // ping-pong's round trip, and the reader should see by how much.
  Progress(o.quiet).line("ping-pong floor (" + std::to_string(o.pingpong_count) +
                         " round trips)...");
  const json pingpong = run_pingpong(o, q, domain, o.realtime, "pingpong");
  const json plain = realtime_requested(o.realtime)
                         ? run_pingpong(o, q, domain, node::RealtimeOptions{}, "pingpong_no_rt")
                         : pingpong;
  // 2. The system, realtime, through the launcher; 3. the analysis of its (last) phase.
  const RunOutcome run = run_experiment(system_run(o, q, domain, slow));
  if (run.results.empty()) throw Error(ExitCode::kError, "the run produced no phase");
  // 4. The floor again, after the loop: a lone ping-pong's p50 moves between runs on a shared
  // machine (43-93 us from one run to the next here), so the floor is the mean of the two.
  Progress(o.quiet).line("ping-pong floor again, after the loop...");
  const json after = run_pingpong(o, q, domain, o.realtime, "pingpong_after");
  const PhaseResult& phase = run.results.back();
  const LatencyAnalysis an = analyze_latency(phase.trace, agent_counts(phase.agent_status));
  const fs::path trace =
      o.out / "phases" /
      (std::to_string(run.results.size()) + "_" + phase.phase->name + ".trace.csv");
  LatencyBenchResult result;
  json& r = result.report;
  r = options_json(o, q, domain, slow);
  r["analysis"] = to_json(an);
  r["plant"] = plant_section(phase.plant_summary);
  add_floor_figures(r, pingpong, plain, after, an.all.loop_us.count > 0 ? an.all.loop_us.p50 : NAN);
  r["run_passed"] = run.passed;
  r["trace"] = trace.string();
  result.json_path = o.out / "latency.json";
  result.plots = write_outputs(o, r, result.json_path, trace);
  return result;
}

namespace {

void print_row(std::ostream& os, const std::string& name, const json& p) {
  char line[200];
  std::snprintf(line, sizeof line, "  %-22s %9s %9s %9s %9s %9s %9zu\n", name.c_str(),
                format_fixed(p["p50"], 1).c_str(), format_fixed(p["p90"], 1).c_str(),
                format_fixed(p["p99"], 1).c_str(), format_fixed(p["p999"], 1).c_str(),
                format_fixed(p["max"], 1).c_str(), p["count"].get<std::size_t>());
  os << line;
}

/// The ping-pong's percentiles as a row (its JSON has the count beside them).
json floor_row(const json& pingpong) {
  json row = pingpong["rtt_us"];
  if (!row.contains("count")) row["count"] = pingpong["round_trips"];
  return row;
}

void print_ratios(std::ostream& os, const json& r) {
  const bool bracketed = r.contains("pingpong_after") && r["pingpong_after"].is_object();
  os << "  loop p50 / ping-pong p50"
     << (bracketed ? " (the mean of before and after the loop)" : "") << " = "
     << format_fixed(r["loop_over_floor_p50"], 2)
     << " (target <= 1.3: " << (r["target_met"].get<bool>() ? "met" : "NOT met") << ")";
  if (bracketed)
    os << "; before " << format_fixed(r["pingpong"]["rtt_us"]["p50"], 1)
       << " us: " << format_fixed(r["loop_over_floor_before_p50"], 2) << ", after "
       << format_fixed(r["pingpong_after"]["rtt_us"]["p50"], 1)
       << " us: " << format_fixed(r["loop_over_floor_after_p50"], 2);
  if (r["pingpong_no_rt"] != r["pingpong"] && !r["loop_over_floor_no_rt_p50"].is_null())
    os << "; ping-pong without the real-time settings p50 "
       << format_fixed(r["pingpong_no_rt"]["rtt_us"]["p50"], 1)
       << " us, loop / that = " << format_fixed(r["loop_over_floor_no_rt_p50"], 2);
  os << "\n";
}

void print_losses(std::ostream& os, const json& r) {
  const auto& a = r["analysis"];
  os << "  tick period mean " << format_fixed(a["tick"]["period_mean_us"], 2) << " us, stddev "
     << format_fixed(a["tick"]["period_stddev_us"], 2) << " us, overruns "
     << a["tick"]["overruns"].get<std::uint64_t>() << "\n";
  os << "  missed ticks " << a["missed_ticks"].get<std::uint64_t>() << " ("
     << format_fixed(a["missed_ticks_pct"], 3) << " %), deadline misses (joint-ticks) "
     << a["deadline_misses"].get<std::uint64_t>() << "; plant counted "
     << r["plant"]["missed_commands"] << " missed commands\n";
  for (const auto& j : a["per_joint"]) {
    os << "  joint " << j["joint"].get<int>() << ": states published " << j["states_published"]
       << ", lost on the way to the agent " << j["states_lost"]
       << "; commands missing at the plant " << j["commands_missing"] << " (lost on the way back "
       << j["commands_lost"] << ")\n";
  }
}

void print_hygiene(std::ostream& os, const json& r) {
  os << "  real-time hygiene (plant):";
  if (r["plant"]["realtime"].empty()) os << " none requested";
  for (const auto& it : r["plant"]["realtime"])
    os << " " << it["name"].get<std::string>() << "="
       << (it["ok"].get<bool>() ? "ok" : "FAILED (" + it["error"].get<std::string>() + ")");
  os << "\n";
  const auto& a = r["analysis"];
  if (a["monotonic_violations"].get<std::uint64_t>() != 0)
    os << "  WARNING: " << a["monotonic_violations"] << " timestamps out of order, e.g. "
       << a["first_violations"][0].get<std::string>() << "\n";
}

}  // namespace

void print_latency_table(std::ostream& os, const json& r) {
  const auto& a = r["analysis"];
  os << "\njointnet bench latency: transport " << r["transport"].get<std::string>() << ", "
     << r["reliability"].get<std::string>() << " (profile " << r["profile"].get<std::string>()
     << ", variant " << r["qos_variant"].get<std::string>() << "), "
     << a["ticks"].get<std::size_t>() << " ticks, " << a["joints"].get<int>() << " joints\n";
  os << "  latency (us)                 p50       p90       p99     p99.9       max     count\n";
  const auto& h = a["all_joints"];
  print_row(os, "plant -> agent", h["plant_to_agent_us"]);
  print_row(os, "agent compute", h["agent_compute_us"]);
  print_row(os, "agent -> plant", h["agent_to_plant_us"]);
  print_row(os, "loop", h["loop_us"]);
  print_row(os, "ping-pong RTT (floor)", floor_row(r["pingpong"]));
  if (r.contains("pingpong_after") && r["pingpong_after"].is_object())
    print_row(os, "ping-pong RTT (after)", floor_row(r["pingpong_after"]));
  for (const auto& j : a["per_joint"])
    print_row(os, "loop joint " + std::to_string(j["joint"].get<int>()), j["loop_us"]);
  print_row(os, "tick start lateness", a["tick"]["start_lateness_us"]);
  print_row(os, "tick period", a["tick"]["period_us"]);
  print_ratios(os, r);
  print_losses(os, r);
  print_hygiene(os, r);
}

}  // namespace jointnet::deploy
