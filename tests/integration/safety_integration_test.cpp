// Issue 12, sections 1 and 2, with real processes over real DDS on loopback (domains 20-22, 37):
// a realtime cold start holds the arm at home without any hold phase; kill -9 of agent 2 mid-run
// puts joint 2's drive in its safe law within the watchdog (PlantStatus says so, the summary
// records it, the lease reports the lost writer) while the other joints keep their controller; a
// restarted agent 2 takes over at the drive's voltage without a jump; a restarted plant is a new
// session the running agents resume bumplessly; a plant frozen for twice its lease re-creates its
// participant and the loop resumes (domain 37); bad --watchdog-ms / --safe-law values are refused
// naming the option.
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "domain_cleanup.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/deploy/analysis/trace.hpp"
#include "jointnet/deploy/experiments/experiment.hpp"
#include "jointnet/deploy/launcher/process.hpp"
#include "jointnet/error.hpp"
#include "jointnet/plant/linearization.hpp"
#include "jointnet/plant/robot_model.hpp"
#include "runtime_test_support.hpp"

namespace jointnet {
namespace {

using namespace std::chrono_literals;
using deploy::ChildProcess;
using runtime_test::arm_design;
using runtime_test::kArm;
using runtime_test::step_references;
using Clock = std::chrono::steady_clock;

constexpr double kMrad = 1e-3;
/// The participant profile of every process of these tests.
const std::string kProfile = dds::kDefaultParticipantProfile;

std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::unique_ptr<ChildProcess> spawn(const std::vector<std::string>& args, const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/";
  return std::make_unique<ChildProcess>(name, args, dir + name + ".log", dir + name + ".out");
}

std::unique_ptr<ChildProcess> start_agent(int joint, int domain, const std::string& tag = "") {
  return spawn({JOINTNET_AGENT_EXE, "--joint", std::to_string(joint), "--domain",
                std::to_string(domain), "--status-period-ms", "50", "--profile", kProfile},
               "safety_agent_" + std::to_string(domain) + "_" + std::to_string(joint) + tag);
}

std::unique_ptr<ChildProcess> start_plant(int domain, double duration_s, const std::string& trace,
                                          const std::string& name) {
  return spawn(
      {JOINTNET_PLANT_EXE, "--robot", kArm, "--domain", std::to_string(domain), "--mode",
       "realtime", "--duration", std::to_string(duration_s), "--trace", trace, "--watchdog-ms",
       "20", "--status-period-ms", "20", "--quiet", "--profile", kProfile},
      name);
}

int wait(ChildProcess& p, std::chrono::milliseconds timeout) {
  if (auto rc = p.wait_for(timeout)) return *rc;
  p.stop();
  return -1;
}

/// The test's participant: the references and gains of every joint (TRANSIENT_LOCAL, so a
/// restarted agent gets them again), the agents' status and the plant's status.
struct Harness {
  explicit Harness(int domain, int joints)
      : participant({"jointnet-safety-test", domain, "", kProfile}),
        gains(participant, joints),
        references(participant, joints),
        status(participant, joints, &wake),
        plant_status(participant, &wake) {}

  /// Waits until every joint 1..n has a status satisfying pred.
  template <class Pred>
  bool wait_agents(int n, Pred pred, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    std::vector<bool> ok(static_cast<std::size_t>(n), false);
    dds::Received<dds::StatusSample> s;
    for (;;) {
      const auto seen = wake.generation();
      std::uint16_t topic_joint = 0;
      while (status.take(s, &topic_joint)) {
        const int i = s.value.joint_id - 1;
        if (s.value.joint_id == topic_joint && i < n && pred(s.value))
          ok[static_cast<std::size_t>(i)] = true;
      }
      if (std::all_of(ok.begin(), ok.end(), [](bool b) { return b; })) return true;
      if (Clock::now() >= deadline) return false;
      wake.wait_until(seen, deadline);
    }
  }

  /// Waits for a PlantStatus satisfying pred; the time it arrived, or nullopt after `timeout`.
  template <class Pred>
  std::optional<Clock::time_point> wait_plant(Pred pred, std::chrono::milliseconds timeout) {
    const auto deadline = Clock::now() + timeout;
    dds::Received<dds::PlantStatusSample> s;
    for (;;) {
      const auto seen = wake.generation();
      while (plant_status.take(s))
        if (pred(s.value)) return Clock::now();
      if (Clock::now() >= deadline) return std::nullopt;
      wake.wait_until(seen, deadline);
    }
  }

  /// Drops the PlantStatus samples received so far (a wait_plant after it sees only newer ones).
  void drain_plant() {
    dds::Received<dds::PlantStatusSample> s;
    while (plant_status.take(s)) {
    }
  }

  void configure(const std::vector<agents::Gains>& g,
                 const std::vector<agents::ReferenceSpec>& refs) {
    const int n = static_cast<int>(g.size());
    ASSERT_TRUE(references.wait_for_every_joint(20s)) << "agents' reference readers not matched";
    ASSERT_TRUE(gains.wait_for_every_joint(20s)) << "agents' gains readers not matched";
    for (int i = 0; i < n; ++i) {
      const auto& r = refs[static_cast<std::size_t>(i)];
      ASSERT_TRUE(references.write(
          deploy::reference_sample(r, static_cast<std::uint16_t>(i + 1), r.version)));
      const auto& k = g[static_cast<std::size_t>(i)];
      dds::GainsSample s;
      s.joint_id = k.joint_id;
      s.version = k.version;
      s.k.assign(k.k.begin(), k.k.end());
      s.feedforward = k.feedforward;
      s.voltage_limit_v = k.voltage_limit_v;
      s.integrate_link_position = k.integrate_link_position;
      ASSERT_TRUE(gains.write(s));
    }
    ASSERT_TRUE(wait_agents(
        n,
        [](const dds::StatusSample& s) {
          return s.reference_version == 1 && s.active_version == 1;
        },
        20s))
        << "not every agent reported reference v1 and gains v1";
  }

  dds::Notifier wake;
  dds::Participant participant;
  dds::JointWriters<dds::GainsTopic> gains;
  dds::JointWriters<dds::ReferenceTopic> references;
  dds::JointReaders<dds::StatusTopic> status;
  dds::Reader<dds::PlantStatusTopic> plant_status;
};

/// Home: the static equilibrium at q = 0 the plant starts from (the motor positions θ_home that
/// hold the links at q = 0 against gravity, and the drives' holding voltages).
struct Home {
  std::vector<double> theta, u;
};
Home home_of(const plant::RobotModel& robot) {
  const int n = robot.num_joints();
  const plant::Equilibrium eq = plant::static_equilibrium(robot, Eigen::VectorXd::Zero(n));
  Home h;
  for (int i = 0; i < n; ++i) {
    h.theta.push_back(eq.x[2 * n + i]);
    h.u.push_back(eq.u[i]);
  }
  return h;
}

/// Hold-at-home references: the controller regulates the motor positions θ to r (eq. 5), so home
/// is r_i = θ_home_i. (With r = 0 the controller's own steady state is θ = 0, the links about
/// 40 mrad below home: a pose, not a start transient.)
std::vector<agents::ReferenceSpec> home_references(const plant::RobotModel& robot) {
  return step_references(robot.num_joints(), -1, 0.0, 0, robot.sample_period_s(),
                         home_of(robot).theta);
}

/// Largest |q_i| (true link position) over rows [from, to) of the trace, every joint or one.
double max_abs_q(const deploy::Trace& tr, std::size_t from, std::size_t to, int joint = -1) {
  double m = 0.0;
  for (std::size_t r = from; r < std::min(to, tr.rows); ++r)
    for (int i = 0; i < tr.num_joints; ++i)
      if (joint < 0 || i == joint) m = std::max(m, std::abs(tr.q(r, i)));
  return m;
}

/// |u_i(k) - u_i(k-1)| over rows [from, to) where both ticks have a command computed with gains.
std::vector<double> per_tick_changes(const deploy::Trace& tr, int i, std::size_t from,
                                     std::size_t to) {
  std::vector<double> d;
  for (std::size_t r = std::max<std::size_t>(from, 1); r < std::min(to, tr.rows); ++r) {
    const auto rr = static_cast<Eigen::Index>(r);
    if (tr.gains_version(rr, i) > 0 && tr.gains_version(rr - 1, i) > 0)
      d.push_back(std::abs(tr.u(rr, i) - tr.u(rr - 1, i)));
  }
  return d;
}

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/// The lines of /proc/<pid>/maps that map a Fast DDS shared-memory port ("(deleted)": a segment
/// that no longer has a name, which its owner no longer reads).
std::string shm_port_maps(pid_t pid) {
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  std::string line, out;
  while (std::getline(maps, line))
    if (line.find("fastrtps_port") != std::string::npos) out += line + "\n";
  return out;
}

class Safety : public ::testing::Test {
 protected:
  void SetUp() override {
    // Also what an earlier run killed mid-way left on these domains: a port segment that a
    // participant of this run would reuse.
    dds::clean_shm();
    for (const int d : {20, 21, 22, 37}) dds::remove_dead_domain_shm(d);
  }
  void TearDown() override { dds::clean_shm(); }
  /// Ends after each test's processes: what a killed agent or a stopped plant left (issue 12).
  const cli_test::DomainCleanup cleanup_{20, 21, 22, 37};
};

TEST_F(Safety, ColdStartHoldsHomeAndAKilledAgentGoesSafeAndResumesBumplessly) {
  constexpr int kDomain = 20;
  const auto robot = plant::RobotModel::load(kArm);
  const int n = robot.num_joints();
  std::vector<std::unique_ptr<ChildProcess>> agents;
  for (int i = 1; i <= n; ++i) agents.push_back(start_agent(i, kDomain));
  Harness h(kDomain, n);
  h.configure(arm_design().gains, home_references(robot));
  ASSERT_FALSE(HasFatalFailure());

  const std::string trace_path = ::testing::TempDir() + "/safety_kill_trace.csv";
  auto plant = start_plant(kDomain, 4.0, trace_path, "safety_plant_kill");
  dds::Reader<dds::StateTopic> watch(h.participant, dds::JointTopic{2});
  {  // let it run 1 s (joint 2's state of tick >= 1000)
    const auto deadline = Clock::now() + 60s;
    dds::Received<dds::StateSample> st;
    bool ran = false;
    while (!ran && Clock::now() < deadline) ran = watch.take_wait(st, 1s) && st.value.tick >= 1000;
    ASSERT_TRUE(ran) << plant->log();
  }

  // kill -9 of agent 2: its drive goes safe within the watchdog, PlantStatus says so. (Statuses
  // queued before the kill are dropped first: on a starved machine one of them can already show
  // the drive safe from an earlier watchdog trip, and the test would time nothing.)
  h.drain_plant();
  agents[1]->signal(SIGKILL);
  const auto killed = Clock::now();
  const auto safe = h.wait_plant(
      [](const dds::PlantStatusSample& s) {
        return s.drive.size() > 1 && s.drive[1] == dds::DriveState::kSafe;
      },
      5s);
  ASSERT_TRUE(safe) << "no PlantStatus reported joint 2's drive safe\n" << plant->log();
  const double noticed_ms = std::chrono::duration<double, std::milli>(*safe - killed).count();
  std::printf("[ kill -9 agent 2 ] PlantStatus reported its drive safe %.1f ms after the kill\n",
              noticed_ms);
  EXPECT_LT(noticed_ms, 500.0);  // 20 ms watchdog + a 20 ms status period, on a loaded machine

  // Restarted agent 2 (gains and reference again from the TRANSIENT_LOCAL writers): its drive
  // leaves the safe law.
  std::this_thread::sleep_for(300ms);
  agents[1] = start_agent(2, kDomain, "_restarted");
  const auto ok = h.wait_plant(
      [](const dds::PlantStatusSample& s) {
        return s.drive.size() > 1 && s.drive[1] == dds::DriveState::kOk && s.watchdog_trips[1] > 0;
      },
      20s);
  ASSERT_TRUE(ok) << "joint 2's drive never resumed\n" << agents[1]->log() << plant->log();
  ASSERT_EQ(wait(*plant, 60s), 0) << plant->log();

  const auto s = nlohmann::json::parse(slurp(plant->stdout_path()));
  const auto& drives = s["drives"];
  std::printf("[ drives ] %s\n", drives.dump().c_str());
  EXPECT_EQ(drives["watchdog_ms"], 20);
  EXPECT_EQ(drives["safe_law"], "zero");
  // Every drive ends ok (joint 2 with its restarted agent). The other joints' drives stay ok
  // unless their own commands are late by more than the watchdog, which a heavily loaded machine
  // can cause (printed above, not asserted).
  for (int i = 0; i < n; ++i) {
    const auto& j = drives["per_joint"][static_cast<std::size_t>(i)];
    EXPECT_EQ(j["final"], "ok") << j.dump();
  }
  const auto& j2 = drives["per_joint"][1];
  EXPECT_GE(j2["watchdog_trips"].get<int>(), 1) << j2.dump();
  EXPECT_GE(j2["safe_ticks"].get<int>(), 300) << j2.dump();  // down >= 300 ms before the restart
  bool went_safe = false, resumed = false, lost = false;
  for (const auto& e : drives["events"]) {
    if (e["joint"] != 2) continue;
    if (e["kind"] == "safe") {
      went_safe = true;
      EXPECT_LT(e["since_last_command_ms"].get<double>(), 30.0) << e.dump();  // 20 ms + a tick
    }
    if (e["kind"] == "resumed") resumed = went_safe;
    if (e["kind"] == "writer_lost") {  // the killed participant's 1 s lease expired
      lost = true;
      EXPECT_LT(e["since_last_command_ms"].get<double>(), 3000.0) << e.dump();
    }
  }
  EXPECT_TRUE(went_safe && resumed) << drives.dump();
  EXPECT_TRUE(lost) << drives.dump();

  const deploy::Trace tr = deploy::read_trace_csv(trace_path);
  ASSERT_EQ(tr.rows, 4000u);
  // Cold start: from tick 0, no hold phase, every link within 1 mrad of home until the kill.
  const double cold = max_abs_q(tr, 0, 1000);
  std::printf("[ cold start ] max |q| over the first 1 s: %.3g mrad\n", cold / kMrad);
  EXPECT_LE(cold, 1.0 * kMrad);
  // The resume: the first command with gains after joint 2's safe rows.
  std::size_t first_safe = 0, resume = 0;
  for (std::size_t r = 1000; r < tr.rows && resume == 0; ++r) {
    const bool with = tr.gains_version(static_cast<Eigen::Index>(r), 1) > 0;
    if (!with && first_safe == 0) first_safe = r;
    if (with && first_safe != 0) resume = r;
  }
  ASSERT_GT(first_safe, 0u);
  ASSERT_GT(resume, first_safe);
  const double typical = median(per_tick_changes(tr, 1, 100, first_safe));
  const auto rr = static_cast<Eigen::Index>(resume);
  const double jump = std::abs(tr.u(rr, 1) - tr.u(rr - 1, 1));
  std::printf(
      "[ resume ] joint 2 safe from tick %zu, resumed at tick %zu: jump %.4g V, typical "
      "per-tick change %.4g V (ratio %.2f)\n",
      first_safe, resume, jump, typical, jump / typical);
  EXPECT_LE(jump, 3.0 * typical);
  for (auto& a : agents) EXPECT_EQ(a->stop(), 0) << a->log();
}

TEST_F(Safety, RestartedPlantIsANewSessionTheRunningAgentsResumeBumplessly) {
  constexpr int kDomain = 21;
  const auto robot = plant::RobotModel::load(kArm);
  const int n = robot.num_joints();
  const Home home = home_of(robot);
  std::vector<std::unique_ptr<ChildProcess>> agents;
  for (int i = 1; i <= n; ++i) agents.push_back(start_agent(i, kDomain));
  Harness h(kDomain, n);
  h.configure(arm_design().gains, home_references(robot));
  ASSERT_FALSE(HasFatalFailure());

  std::vector<std::uint64_t> sessions;
  for (int run = 1; run <= 2; ++run) {
    const std::string trace_path =
        ::testing::TempDir() + "/safety_session" + std::to_string(run) + ".csv";
    auto plant = start_plant(kDomain, 1.0, trace_path, "safety_plant_" + std::to_string(run));
    ASSERT_EQ(wait(*plant, 60s), 0) << plant->log();
    const auto s = nlohmann::json::parse(slurp(plant->stdout_path()));
    sessions.push_back(s["session_id"].get<std::uint64_t>());
    const deploy::Trace tr = deploy::read_trace_csv(trace_path);
    ASSERT_EQ(tr.rows, 1000u);
    // Each joint's first command (tick 0, or tick 1 when the agent's command writer had not yet
    // matched the new plant's reader) was computed with gains and continues from the drive's
    // holding voltage: a step no larger than 3x the joint's typical per-tick change.
    for (int i = 0; i < n; ++i) {
      std::size_t f = 0;
      while (f < tr.rows && tr.gains_version(static_cast<Eigen::Index>(f), i) == 0) ++f;
      ASSERT_LT(f, 5u) << "run " << run << " joint " << i + 1;
      const double typical = median(per_tick_changes(tr, i, 10, tr.rows));
      const double step =
          std::abs(tr.u(static_cast<Eigen::Index>(f), i) - home.u[static_cast<std::size_t>(i)]);
      std::printf(
          "[ plant session %d ] joint %d: first command at tick %zu, %.3g V from the "
          "holding voltage (typical per-tick change %.3g V)\n",
          run, i + 1, f, step, typical);
      EXPECT_LE(step, 3.0 * typical * static_cast<double>(f + 1))
          << "run " << run << " joint " << i + 1;
    }
    const double m = max_abs_q(tr, 0, tr.rows);
    std::printf("[ plant session %d ] max |q| %.3g mrad\n", run, m / kMrad);
    EXPECT_LE(m, 1.0 * kMrad) << "run " << run;
    for (const auto& j : s["drives"]["per_joint"]) EXPECT_EQ(j["watchdog_trips"], 0) << j.dump();
  }
  EXPECT_NE(sessions[0], sessions[1]);
  EXPECT_GT(sessions[0], 0u);
  const std::uint64_t second = sessions[1];
  EXPECT_TRUE(h.wait_agents(
      n, [second](const dds::StatusSample& s) { return s.plant_session_id == second; }, 10s))
      << "the agents did not report the second plant session";
  for (auto& a : agents) {
    EXPECT_FALSE(a->poll()) << "an agent ended: " << a->log();
    EXPECT_NE(a->log().find("plant session " + std::to_string(second)), std::string::npos)
        << a->log();
    EXPECT_EQ(a->stop(), 0) << a->log();
  }
}

// A plant stopped (SIGSTOP) for 2 s, twice its 1 s participant lease, in a realtime run (domain
// 37): its peers drop it, and Fast DDS 2.9 would never match it again (NOTES.md session 5). On
// waking it re-creates its participant, the agents hear it again and answer, every drive leaves
// the safe law its watchdog put it in, and the run ends normally.
//
// Session 6 disabled it (15 of 16 runs passed; once joints 1-3 never resumed, cause not found).
// Session 7: 2 of 16 runs beside a busy loop at load 5-6 failed, and in both every joint had
// resumed (999-1000 of 1000 ticks of its commands in the last second): the summary's event list
// was full of deadline misses, and the safe or resumed events the test judged were dropped. The
// plant now keeps half of its event list for the other events, and the test judges resumption on
// the trace (NOTES.md session 7).
TEST_F(Safety, AFrozenPlantReCreatesItsParticipantAndTheLoopResumes) {
  constexpr int kDomain = 37;
  const auto robot = plant::RobotModel::load(kArm);
  const int n = robot.num_joints();
  std::vector<std::unique_ptr<ChildProcess>> agents;
  for (int i = 1; i <= n; ++i) agents.push_back(start_agent(i, kDomain));
  Harness h(kDomain, n);
  h.configure(arm_design().gains, home_references(robot));
  ASSERT_FALSE(HasFatalFailure());

  const std::string trace_path = ::testing::TempDir() + "/safety_frozen_trace.csv";
  auto plant = start_plant(kDomain, 8.0, trace_path, "safety_plant_frozen");
  std::uint64_t stop_tick = 0;
  {  // let it run 1.5 s (joint 1's state of tick >= 1500)
    dds::Reader<dds::StateTopic> watch(h.participant, dds::JointTopic{1});
    const auto deadline = Clock::now() + 60s;
    dds::Received<dds::StateSample> st;
    while (stop_tick < 1500 && Clock::now() < deadline)
      if (watch.take_wait(st, 1s)) stop_tick = st.value.tick;
    ASSERT_GE(stop_tick, 1500u) << plant->log();
  }
  const std::string maps_before = shm_port_maps(plant->pid());
  ASSERT_EQ(::kill(plant->pid(), SIGSTOP), 0);
  std::this_thread::sleep_for(2s);  // the freeze itself (2 leases), not a wait for an event
  ASSERT_EQ(::kill(plant->pid(), SIGCONT), 0);

  EXPECT_TRUE(plant->wait_for_log("re-creating its DDS participant", 10s)) << plant->log();
  // Printed if a joint never resumes: the plant's port mappings before the freeze and once the
  // new participant has mapped its own (the rebuild takes milliseconds).
  std::string plant_maps = shm_port_maps(plant->pid());
  for (const auto until = Clock::now() + 2s; plant_maps == maps_before && Clock::now() < until;)
    plant_maps = shm_port_maps(plant->pid());
  ASSERT_EQ(wait(*plant, 60s), 0) << plant->log();

  const auto s = nlohmann::json::parse(slurp(plant->stdout_path()));
  EXPECT_EQ(s["participant_rebuilds"], 1) << s.dump();
  const auto& drives = s["drives"];
  std::printf("[ drives ] %s\n", drives["per_joint"].dump().c_str());
  const deploy::Trace tr = deploy::read_trace_csv(trace_path);
  ASSERT_EQ(tr.rows, 8000u);
  for (int i = 0; i < n; ++i) {  // every drive went safe during the freeze and resumed
    const auto& j = drives["per_joint"][static_cast<std::size_t>(i)];
    EXPECT_GE(j["watchdog_trips"].get<int>(), 1) << j.dump();
    EXPECT_EQ(j["final"], "ok") << j.dump();  // it left the safe law again
    // The agents answered the new participant: from the trace (the summary's event list is
    // capped; on a loaded machine deadline misses fill it), the first tick after the freeze
    // without the joint's command, and the first after it with one computed with gains again.
    // (Not judged on this test's own AgentStatus reader: in 1 of 6 runs it heard no status of
    // one agent after the freeze while that agent's commands reached the plant; cause not found,
    // NOTES.md session 6.)
    std::size_t safe_at = 0, resumed_at = 0;
    for (std::size_t r = stop_tick; r < tr.rows && resumed_at == 0; ++r) {
      const bool with = tr.gains_version(static_cast<Eigen::Index>(r), i) > 0;
      if (safe_at == 0 && !with) safe_at = r;
      if (safe_at != 0 && with) resumed_at = r;
    }
    EXPECT_GT(safe_at, 0u) << "joint " << i + 1 << " never lost its commands";
    EXPECT_GT(resumed_at, safe_at)
        << "joint " << i + 1 << ": " << drives["events"].dump() << "\nagent " << i + 1
        << "'s log:\n"
        << agents[static_cast<std::size_t>(i)]->log() << "\nits shared-memory port mappings:\n"
        << shm_port_maps(agents[static_cast<std::size_t>(i)]->pid())
        << "the plant's before the freeze:\n"
        << maps_before << "after the rebuild:\n"
        << plant_maps;
    std::printf("[ frozen plant ] joint %d: no command from tick %zu, resumed at tick %zu\n", i + 1,
                safe_at, resumed_at);
  }
  // The last second: every joint's commands (with gains) are applied again; without the rebuild
  // none would be. At least half of the ticks: a loaded machine makes commands miss their tick
  // (the trace's gains version is 0 where none was applied).
  for (int i = 0; i < n; ++i) {
    std::size_t with = 0;
    for (std::size_t r = 7000; r < tr.rows; ++r)
      if (tr.gains_version(static_cast<Eigen::Index>(r), i) > 0) ++with;
    std::printf("[ last second ] joint %d: commands with gains in %zu of 1000 ticks\n", i + 1,
                with);
    EXPECT_GE(with, 500u) << "joint " << i + 1 << ": commands in " << with << " of 1000 ticks";
  }
  for (auto& a : agents) EXPECT_EQ(a->stop(), 0) << a->log();
}

TEST_F(Safety, BadWatchdogAndSafeLawValuesAreRefusedNamingTheOption) {
  const std::vector<std::vector<std::string>> bad = {
      {"--watchdog-ms", "0"},       {"--watchdog-ms", "-5"},      {"--watchdog-ms", "fast"},
      {"--safe-law", "brake"},      {"--safe-law", "damping:-1"}, {"--safe-law", "damping:"},
      {"--status-period-ms", "-1"},
  };
  int i = 0;
  for (const auto& args : bad) {
    std::vector<std::string> argv = {
        JOINTNET_PLANT_EXE,       "--robot", kArm, "--domain", "22", "--mode", "realtime",
        "--discovery-timeout-ms", "1000"};
    argv.insert(argv.end(), args.begin(), args.end());
    auto p = spawn(argv, "safety_bad_" + std::to_string(i++));
    const int rc = wait(*p, 30s);
    EXPECT_NE(rc, 0) << args[0] << " " << args[1];
    EXPECT_NE(rc, static_cast<int>(ExitCode::kNotDiscovered)) << args[0] << " " << args[1];
    const std::string log = p->log();
    EXPECT_NE(log.find(args[0]), std::string::npos) << log;
    EXPECT_NE(log.find(args[1]), std::string::npos) << log;
  }
}

}  // namespace
}  // namespace jointnet
