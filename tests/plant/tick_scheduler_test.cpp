// The plant's tick scheduler (plant/node/tick_scheduler.hpp) without DDS: a fake transport
// delivers commands at chosen receive times and a fake clock stands in for CLOCK_MONOTONIC, so
// every branch of lockstep and realtime is reached deterministically. The last tests count heap
// allocations on the periodic path (this binary interposes malloc, as plant_alloc_test does).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <deque>
#include <vector>

#include "jointnet/error.hpp"
#include "tick_scheduler.hpp"

namespace {
std::atomic<long> g_allocations{0};
}

extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t size) {
  ++g_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  ++g_allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  ++g_allocations;
  return __libc_realloc(p, size);
}
}

namespace jointnet::plant {
namespace {

constexpr std::int64_t kMs = 1000000;
constexpr std::int64_t kUs = 1000;
constexpr std::int64_t kT = 1 * kMs;  // the period
constexpr int kJoints = 4;

dds::CommandSample command(int joint, std::uint64_t tick, double u = 0.0) {
  dds::CommandSample c;
  c.joint_id = static_cast<std::uint16_t>(joint);
  c.tick = tick;
  c.u = u;
  return c;
}

/// A distinct voltage per joint and tick, so that a test sees which command was applied.
double volts(int joint, std::uint64_t tick) { return joint + 0.01 * static_cast<double>(tick); }

/// The fake clock: CLOCK_MONOTONIC ns, moved only by the test.
struct FakeClock {
  std::int64_t now = 5'000 * kMs;
};

/// The fake transport: commands queued with the instant they reach the plant, taken in arrival
/// order once the clock has passed it (a command sent on another joint's topic keeps that topic).
class FakeTransport {
 public:
  struct Delivery {
    dds::CommandSample c;
    std::uint16_t topic = 0;
    std::int64_t receive_ns = 0;
  };

  /// Joint `joint`'s command of `tick` (voltage volts(joint, tick)), arriving at `at_ns`.
  void send(int joint, std::uint64_t tick, std::int64_t at_ns, int topic = 0) {
    queue_.push_back({command(joint, tick, volts(joint, tick)),
                      static_cast<std::uint16_t>(topic == 0 ? joint : topic), at_ns});
    std::stable_sort(queue_.begin(), queue_.end(), [](const Delivery& a, const Delivery& b) {
      return a.receive_ns < b.receive_ns;
    });
  }
  bool take(std::int64_t now, Delivery& out) {
    if (queue_.empty() || queue_.front().receive_ns > now) return false;
    out = queue_.front();
    queue_.pop_front();
    return true;
  }
  /// When the next command arrives (INT64_MAX if none is queued).
  std::int64_t next_arrival() const {
    return queue_.empty() ? INT64_MAX : queue_.front().receive_ns;
  }
  bool empty() const { return queue_.empty(); }

 private:
  std::deque<Delivery> queue_;
};

/// What the shell did with an applied command.
struct Applied {
  int joint = 0;  // 1..n
  double u = 0.0;
  double offset_s = 0.0;
  std::uint64_t ticks_late = 0;
  bool ends_safe = false;
};

/// One tick as the node shell runs it: begin, take every command that has arrived and hand it to
/// the scheduler, poll, sleep (the fake clock jumps to the next arrival or the deadline) until the
/// scheduler stops waiting; then close the sample and complete the tick. Lockstep ticks that time
/// out are not completed (the run ends). Realtime ticks begin at `wake_ns` (default: on time).
struct TickResult {
  std::uint64_t tick = 0;
  TickState state = TickState::kWaiting;
  SampleEnd end;
  DriveUpdate drives;  // realtime: the watchdog's decision at the tick's start
  std::vector<Applied> applied;
  std::vector<CommandVerdict> verdicts;
};

TickResult run_tick(TickScheduler& s, FakeTransport& bus, FakeClock& clock,
                    std::int64_t wake_ns = 0) {
  TickResult r;
  if (s.mode() == PlantMode::kRealtime)
    clock.now = wake_ns != 0 ? wake_ns : std::max(clock.now, s.tick_start_ns(s.next_tick()));
  r.tick = s.begin_tick(clock.now);
  const std::array<double, kJoints> thetad{0.5, -0.5, 1.0, 0.0};  // measured motor velocities
  r.drives = s.update_drives(clock.now, thetad);
  for (;;) {
    FakeTransport::Delivery d;
    while (bus.take(clock.now, d)) {
      const CommandAction a = s.on_command(d.c, d.topic, d.receive_ns);
      r.verdicts.push_back(a.verdict);
      if (a.apply()) r.applied.push_back({a.joint + 1, a.u, a.offset_s, a.ticks_late, a.ends_safe});
    }
    r.state = s.poll(clock.now);
    if (r.state != TickState::kWaiting) break;
    clock.now = std::min(bus.next_arrival(), s.deadline_ns());
  }
  if (r.state == TickState::kTimeout) return r;
  r.end = s.close_sample();
  clock.now += 100 * kUs;  // the physics
  s.complete_tick(clock.now);
  return r;
}

TickSchedulerOptions lockstep_options(std::uint64_t ticks = 10) {
  TickSchedulerOptions o;
  o.mode = PlantMode::kLockstep;
  o.joints = kJoints;
  o.ticks = ticks;
  o.period_ns = kT;
  o.lockstep_timeout_ns = 2000 * kMs;
  return o;
}

TickSchedulerOptions realtime_options(std::uint64_t ticks = 100) {
  TickSchedulerOptions o = lockstep_options(ticks);
  o.mode = PlantMode::kRealtime;
  o.watchdog_ns = 5 * kMs;
  return o;
}

std::vector<int> joints_of(std::span<const std::uint16_t> s) { return {s.begin(), s.end()}; }

// ---------------------------------------------------------------------------------------------
// Construction

TEST(TickScheduler, RefusesOptionsThatAreNotPositiveNamingTheField) {
  const auto refused = [](auto change, const char* field) {
    TickSchedulerOptions o = realtime_options();
    change(o);
    try {
      TickScheduler s(o);
      ADD_FAILURE() << field << ": accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  refused([](TickSchedulerOptions& o) { o.joints = 0; }, "joints");
  refused([](TickSchedulerOptions& o) { o.ticks = 0; }, "ticks");
  refused([](TickSchedulerOptions& o) { o.period_ns = 0; }, "period_ns");
  refused([](TickSchedulerOptions& o) { o.lockstep_timeout_ns = -1; }, "lockstep_timeout_ns");
  refused([](TickSchedulerOptions& o) { o.watchdog_ns = 0; }, "watchdog_ns");
  refused([](TickSchedulerOptions& o) { o.damping_v_s_per_rad = -1.0; }, "damping_v_s_per_rad");
  refused([](TickSchedulerOptions& o) { o.voltage_limit_v = {1.0, 1.0}; }, "voltage_limit_v");
  refused(
      [](TickSchedulerOptions& o) {
        o.voltage_limit_v = {1.0, 1.0, 0.0, 1.0};
      },
      "voltage_limit_v[2]");
  refused([](TickSchedulerOptions& o) { o.initial_u = {0.0, NAN, 0.0, 0.0}; }, "initial_u[1]");
  refused([](TickSchedulerOptions& o) { o.safe_law = SafeLaw::kDamping; }, "voltage_limit_v");
  EXPECT_NO_THROW(TickScheduler{realtime_options()});
}

TEST(TickScheduler, NamesItsVerdictsAndModes) {
  EXPECT_STREQ(to_string(CommandVerdict::kApply), "apply");
  EXPECT_STREQ(to_string(CommandVerdict::kForeign), "foreign");
  EXPECT_STREQ(to_string(CommandVerdict::kStale), "stale");
  EXPECT_STREQ(to_string(CommandVerdict::kDuplicate), "duplicate");
  EXPECT_STREQ(to_string(CommandVerdict::kFuture), "future");
  EXPECT_STREQ(to_string(CommandVerdict::kBadValue), "bad_value");
  EXPECT_STREQ(to_string(CommandVerdict::kSafeHeld), "safe_held");
  EXPECT_STREQ(to_string(DriveEvent::Kind::kSafe), "safe");
  EXPECT_STREQ(to_string(DriveEvent::Kind::kResumed), "resumed");
  EXPECT_STREQ(to_string(DriveEvent::Kind::kDeadlineMissed), "deadline_missed");
  EXPECT_STREQ(to_string(DriveEvent::Kind::kWriterLost), "writer_lost");
  EXPECT_STREQ(to_string(SafeLaw::kZero), "zero");
  EXPECT_STREQ(to_string(SafeLaw::kDamping), "damping");
  EXPECT_STREQ(to_string(PlantMode::kLockstep), "lockstep");
  EXPECT_STREQ(to_string(PlantMode::kRealtime), "realtime");
}

// ---------------------------------------------------------------------------------------------
// Lockstep

TEST(TickSchedulerLockstep, AllCommandsArriveAndTheTickCompletes) {
  TickScheduler s(lockstep_options(3));
  FakeTransport bus;
  FakeClock clock;
  for (std::uint64_t k = 0; k < 3; ++k) {
    for (int j = 1; j <= kJoints; ++j) bus.send(j, k, clock.now + j * 50 * kUs);
    const TickResult r = run_tick(s, bus, clock);
    EXPECT_EQ(r.tick, k);
    EXPECT_EQ(r.state, TickState::kComplete);
    ASSERT_EQ(r.applied.size(), 4u);
    for (int j = 1; j <= kJoints; ++j) {
      const Applied& a = r.applied[static_cast<std::size_t>(j - 1)];
      EXPECT_EQ(a.joint, j);
      EXPECT_EQ(a.u, volts(j, k));
      EXPECT_EQ(a.offset_s, 0.0);  // lockstep: held over the whole sample
      EXPECT_EQ(a.ticks_late, 0u);
    }
    EXPECT_EQ(r.drives.safe, 0);  // lockstep has no watchdog
  }
  EXPECT_TRUE(s.done());
  EXPECT_EQ(s.counters().ticks_done, 3u);
  EXPECT_EQ(s.counters().stale, 0u);
  EXPECT_EQ(s.counters().foreign, 0u);
  EXPECT_EQ(s.missed_total(), 0u);  // realtime-only figure
}

TEST(TickSchedulerLockstep, OutOfOrderArrivalWaitsForTheLastJoint) {
  TickScheduler s(lockstep_options());
  const std::int64_t t0 = 5'000 * kMs;
  ASSERT_EQ(s.begin_tick(t0), 0u);
  EXPECT_EQ(s.deadline_ns(), t0 + 2000 * kMs);  // the timeout counts from the tick's start
  int expected_pending = kJoints;
  for (const int j : {3, 1, 4}) {
    EXPECT_TRUE(s.on_command(command(j, 0, 1.0), static_cast<std::uint16_t>(j), t0).apply());
    EXPECT_EQ(s.pending(), --expected_pending);
    EXPECT_EQ(s.poll(t0 + 10 * kMs), TickState::kWaiting);
  }
  EXPECT_EQ(joints_of(s.missing_joints()), std::vector<int>{2});
  const CommandAction last = s.on_command(command(2, 0, -3.5), 2, t0 + 20 * kMs);
  ASSERT_TRUE(last.apply());
  EXPECT_EQ(last.joint, 1);  // 0-based
  EXPECT_EQ(last.u, -3.5);
  EXPECT_EQ(s.poll(t0 + 20 * kMs), TickState::kComplete);
  EXPECT_TRUE(s.missing_joints().empty());
  // Complete even after the deadline: the commands are all there.
  EXPECT_EQ(s.poll(t0 + 5000 * kMs), TickState::kComplete);
}

TEST(TickSchedulerLockstep, DuplicateIsDroppedAndCountedAsStale) {
  TickScheduler s(lockstep_options());
  s.begin_tick(0);
  ASSERT_TRUE(s.on_command(command(2, 0, 1.0), 2, 10).apply());
  const CommandAction again = s.on_command(command(2, 0, 9.0), 2, 20);
  EXPECT_EQ(again.verdict, CommandVerdict::kDuplicate);
  EXPECT_EQ(again.joint, 1);
  EXPECT_EQ(s.pending(), kJoints - 1);  // counted once
  EXPECT_EQ(s.counters().stale, 1u);
  EXPECT_EQ(s.counters().duplicates, 1u);
}

TEST(TickSchedulerLockstep, CommandOfAnEarlierTickIsStale) {
  TickScheduler s(lockstep_options());
  FakeTransport bus;
  FakeClock clock;
  for (int j = 1; j <= kJoints; ++j) bus.send(j, 0, clock.now);
  ASSERT_EQ(run_tick(s, bus, clock).state, TickState::kComplete);
  // Tick 1: a repeat of joint 1's tick-0 command first, then the real ones.
  bus.send(1, 0, clock.now + 1);
  for (int j = 1; j <= kJoints; ++j) bus.send(j, 1, clock.now + 2);
  const TickResult r = run_tick(s, bus, clock);
  EXPECT_EQ(r.state, TickState::kComplete);
  ASSERT_EQ(r.verdicts.size(), 5u);
  EXPECT_EQ(r.verdicts.front(), CommandVerdict::kStale);
  ASSERT_EQ(r.applied.size(), 4u);
  EXPECT_EQ(r.applied[0].u, volts(1, 1));
  EXPECT_EQ(s.counters().stale, 1u);
  EXPECT_EQ(s.counters().duplicates, 0u);
}

TEST(TickSchedulerLockstep, CommandOfAFutureTickIsDroppedAndCountedAsStale) {
  TickScheduler s(lockstep_options());
  s.begin_tick(0);
  const CommandAction a = s.on_command(command(4, 5), 4, 10);
  EXPECT_EQ(a.verdict, CommandVerdict::kFuture);
  EXPECT_EQ(s.pending(), kJoints);
  EXPECT_EQ(s.counters().stale, 1u);  // the summary's stale_commands counts all three kinds
  EXPECT_EQ(s.counters().future, 1u);
}

TEST(TickSchedulerLockstep, ForeignJointIdOnATopicIsIgnoredAndCounted) {
  TickScheduler s(lockstep_options());
  s.begin_tick(0);
  // Joint 9 (the robot has 4) and joint 2 on joint 4's topic, joint 0 on its own "topic".
  const CommandAction nine = s.on_command(command(9, 0), 4, 10);
  EXPECT_EQ(nine.verdict, CommandVerdict::kForeign);
  EXPECT_EQ(nine.joint, -1);
  EXPECT_EQ(s.on_command(command(2, 0), 4, 10).verdict, CommandVerdict::kForeign);
  EXPECT_EQ(s.on_command(command(0, 0), 0, 10).verdict, CommandVerdict::kForeign);
  EXPECT_EQ(s.counters().foreign, 3u);
  EXPECT_EQ(s.refused_per_joint()[3], 2u);  // counted for the topic's joint, when it has one
  EXPECT_EQ(s.counters().stale, 0u);
  EXPECT_EQ(s.pending(), kJoints);  // none of them answered joint 2 or 4
  EXPECT_TRUE(s.on_command(command(2, 0), 2, 10).apply());
}

TEST(TickSchedulerLockstep, TimeoutNamesTheSilentJoints) {
  TickScheduler s(lockstep_options());
  FakeTransport bus;
  FakeClock clock;
  const std::int64_t start = clock.now;
  bus.send(1, 0, start + 1 * kMs);
  bus.send(3, 0, start + 2 * kMs);
  bus.send(9, 0, start + 3 * kMs, 4);  // on joint 4's topic: not joint 4's answer
  bus.send(4, 5, start + 4 * kMs);     // another tick: not the answer either
  const TickResult r = run_tick(s, bus, clock);
  EXPECT_EQ(r.state, TickState::kTimeout);
  EXPECT_EQ(clock.now, start + 2000 * kMs);  // waited exactly until the deadline
  EXPECT_EQ(s.poll(start + 2000 * kMs - 1), TickState::kWaiting);
  EXPECT_EQ(joints_of(s.missing_joints()), (std::vector<int>{2, 4}));
  EXPECT_EQ(s.counters().ticks_done, 0u);  // the tick did not complete
  EXPECT_EQ(s.counters().foreign, 1u);
  EXPECT_EQ(s.counters().stale, 1u);
}

TEST(TickSchedulerLockstep, RecordsPerTickStatisticsOfCompletedTicksOnly) {
  TickScheduler s(lockstep_options(4));
  for (std::int64_t k = 0; k < 3; ++k) {
    const std::int64_t t0 = 1000 * kMs * (k + 1);
    s.begin_tick(t0);
    s.set_publish_ns(10 + k);
    s.add_physics_ns(100 + k);
    s.add_physics_ns(1000);  // pieces add up
    for (int j = 1; j <= kJoints; ++j)
      s.on_command(command(j, static_cast<std::uint64_t>(k)), static_cast<std::uint16_t>(j), t0);
    s.close_sample();
    s.complete_tick(t0 + 300 * kUs + k);
  }
  s.begin_tick(9000 * kMs);  // a 4th tick that never completes
  s.add_physics_ns(77);
  ASSERT_EQ(s.physics_ns().size(), 3u);
  ASSERT_EQ(s.publish_ns().size(), 3u);
  ASSERT_EQ(s.tick_wall_ns().size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(s.physics_ns()[k], 1100 + static_cast<std::int64_t>(k));
    EXPECT_EQ(s.publish_ns()[k], 10 + static_cast<std::int64_t>(k));
    EXPECT_EQ(s.tick_wall_ns()[k], 300 * kUs + static_cast<std::int64_t>(k));
  }
  EXPECT_FALSE(s.done());
}

// ---------------------------------------------------------------------------------------------
// Realtime

TEST(TickSchedulerRealtime, AbsoluteScheduleStartsTwoPeriodsAhead) {
  TickScheduler s(realtime_options());
  s.start(7 * kMs);
  EXPECT_EQ(s.tick_start_ns(0), 9 * kMs);
  EXPECT_EQ(s.tick_start_ns(1000), 9 * kMs + 1000 * kT);
  EXPECT_EQ(s.begin_tick(9 * kMs), 0u);
  EXPECT_EQ(s.deadline_ns(), 10 * kMs);  // the end of sample 0
}

TEST(TickSchedulerRealtime, OnTimeCommandTakesEffectAtItsArrivalOffset) {
  TickScheduler s(realtime_options());
  FakeTransport bus;
  FakeClock clock;
  s.start(clock.now);
  const std::int64_t t0 = s.tick_start_ns(0);
  for (int j = 1; j <= kJoints; ++j) bus.send(j, 0, t0 + j * 150 * kUs);
  const TickResult r = run_tick(s, bus, clock);
  EXPECT_EQ(r.state, TickState::kComplete);  // all four: the sample can be finished at once
  ASSERT_EQ(r.applied.size(), 4u);
  for (int j = 1; j <= kJoints; ++j) {
    const Applied& a = r.applied[static_cast<std::size_t>(j - 1)];
    EXPECT_EQ(a.joint, j);
    EXPECT_EQ(a.u, volts(j, 0));
    EXPECT_DOUBLE_EQ(a.offset_s, j * 150e-6);
    EXPECT_EQ(a.ticks_late, 0u);
  }
  EXPECT_EQ(clock.now, t0 + 600 * kUs + 100 * kUs);  // completed right after the last arrival
  EXPECT_EQ(r.end.missed, 0);
  EXPECT_EQ(s.counters().late_applied, 0u);
}

TEST(TickSchedulerRealtime, LateCommandIsAppliedInTheNextTickAndCounted) {
  TickScheduler s(realtime_options());
  FakeTransport bus;
  FakeClock clock;
  s.start(clock.now);
  const std::int64_t t0 = s.tick_start_ns(0);
  for (const int j : {1, 3, 4}) bus.send(j, 0, t0 + 200 * kUs);
  bus.send(2, 0, t0 + kT + 300 * kUs);  // joint 2's tick-0 command: 300 µs into sample 1
  const TickResult first = run_tick(s, bus, clock);
  EXPECT_EQ(first.state, TickState::kSampleOver);
  EXPECT_EQ(first.end.missed, 1);
  EXPECT_EQ(s.missed_per_joint()[1], 1u);

  for (int j = 1; j <= kJoints; ++j) bus.send(j, 1, s.tick_start_ns(1) + 500 * kUs);
  const TickResult second = run_tick(s, bus, clock);
  ASSERT_EQ(second.applied.size(), 5u);
  const Applied& late = second.applied.front();
  EXPECT_EQ(late.joint, 2);
  EXPECT_EQ(late.u, volts(2, 0));
  EXPECT_EQ(late.ticks_late, 1u);
  EXPECT_DOUBLE_EQ(late.offset_s, 300e-6);        // offset in the sample it arrived in
  EXPECT_EQ(second.state, TickState::kComplete);  // the late one did not count for tick 1...
  EXPECT_EQ(second.applied.back().u, volts(4, 1));
  EXPECT_EQ(second.end.missed, 0);  // ...and tick 1's own commands all arrived
  EXPECT_EQ(s.counters().late_applied, 1u);
  EXPECT_EQ(s.missed_total(), 1u);
}

TEST(TickSchedulerRealtime, CommandThatWaitedBeforeTheSampleHasANegativeOffset) {
  TickScheduler s(realtime_options());
  s.start(0);
  s.begin_tick(s.tick_start_ns(0));
  s.close_sample();
  s.complete_tick(s.tick_start_ns(1));
  // Joint 1's tick-0 command arrived while the plant slept before tick 1.
  s.begin_tick(s.tick_start_ns(1) + 50 * kUs);
  const CommandAction a = s.on_command(command(1, 0), 1, s.tick_start_ns(1) - 20 * kUs);
  ASSERT_TRUE(a.apply());
  EXPECT_DOUBLE_EQ(a.offset_s, -20e-6);  // SampleIntegrator clamps it to the offset reached
  EXPECT_EQ(a.ticks_late, 1u);
}

TEST(TickSchedulerRealtime, StaleCommandsAtOrBeforeTheLastAppliedAreDropped) {
  TickScheduler s(realtime_options());
  s.start(0);
  s.begin_tick(s.tick_start_ns(0));
  s.close_sample();
  s.complete_tick(s.tick_start_ns(1));
  s.begin_tick(s.tick_start_ns(1));
  const std::int64_t at = s.tick_start_ns(1) + 100 * kUs;
  ASSERT_TRUE(s.on_command(command(3, 1), 3, at).apply());
  // The same tick again, then the older tick 0 after tick 1 was applied: both ≤ last applied.
  EXPECT_EQ(s.on_command(command(3, 1), 3, at).verdict, CommandVerdict::kStale);
  EXPECT_EQ(s.on_command(command(3, 0), 3, at).verdict, CommandVerdict::kStale);
  EXPECT_EQ(s.counters().stale, 2u);
  EXPECT_EQ(s.counters().late_applied, 0u);
  EXPECT_EQ(s.pending(), kJoints - 1);
}

TEST(TickSchedulerRealtime, FutureTickIsDropped) {
  TickScheduler s(realtime_options());
  s.start(0);
  s.begin_tick(s.tick_start_ns(0));
  EXPECT_EQ(s.on_command(command(1, 1), 1, s.tick_start_ns(0)).verdict, CommandVerdict::kFuture);
  EXPECT_EQ(s.counters().future, 1u);
  EXPECT_EQ(s.counters().stale, 1u);
  // Tick 1's command is still applied once tick 1 runs: a dropped future command is no "last
  // applied".
  s.close_sample();
  s.complete_tick(s.tick_start_ns(1));
  s.begin_tick(s.tick_start_ns(1));
  EXPECT_TRUE(s.on_command(command(1, 1), 1, s.tick_start_ns(1)).apply());
}

TEST(TickSchedulerRealtime, ForeignCommandIsIgnored) {
  TickScheduler s(realtime_options());
  s.start(0);
  s.begin_tick(s.tick_start_ns(0));
  EXPECT_EQ(s.on_command(command(2, 0), 1, s.tick_start_ns(0)).verdict, CommandVerdict::kForeign);
  EXPECT_EQ(s.on_command(command(5, 0), 5, s.tick_start_ns(0)).verdict, CommandVerdict::kForeign);
  EXPECT_EQ(s.counters().foreign, 2u);
  EXPECT_EQ(s.pending(), kJoints);
}

TEST(TickSchedulerRealtime, MissingCommandsAreCountedPerJoint) {
  TickScheduler s(realtime_options());
  FakeTransport bus;
  FakeClock clock;
  s.start(clock.now);
  for (std::uint64_t k = 0; k < 3; ++k) {
    for (const int j : {1, 2, 4}) bus.send(j, k, s.tick_start_ns(k) + 400 * kUs);
    if (k == 1) bus.send(4, 99, s.tick_start_ns(k) + 500 * kUs);  // future: dropped
    const TickResult r = run_tick(s, bus, clock);
    EXPECT_EQ(r.state, TickState::kSampleOver) << "tick " << k;
    EXPECT_EQ(clock.now, s.tick_start_ns(k + 1) + 100 * kUs);  // waited the whole sample
    EXPECT_EQ(r.end.missed, 1);
  }
  const std::vector<std::uint64_t> missed(s.missed_per_joint().begin(), s.missed_per_joint().end());
  EXPECT_EQ(missed, (std::vector<std::uint64_t>{0, 0, 3, 0}));
  EXPECT_EQ(s.missed_total(), 3u);
}

TEST(TickSchedulerRealtime, SampleIsOverAtItsEnd) {
  TickScheduler s(realtime_options());
  s.start(0);
  s.begin_tick(s.tick_start_ns(0));
  EXPECT_EQ(s.poll(s.tick_start_ns(1) - 1), TickState::kWaiting);
  EXPECT_EQ(s.poll(s.tick_start_ns(1)), TickState::kSampleOver);
}

/// Sends joint `joint`'s command of tick k (with gains) 100 µs into sample k.
void feed(FakeTransport& bus, const TickScheduler& s, int joint, std::uint64_t k) {
  bus.send(joint, k, s.tick_start_ns(k) + 100 * kUs);
}

TEST(TickSchedulerRealtime, SilentJointGoesToItsSafeLawAfterTheWatchdogAndResumes) {
  TickScheduler s(realtime_options());  // watchdog 5 ms = 5 T
  FakeTransport bus;
  FakeClock clock;
  s.start(clock.now);
  for (int j = 1; j <= kJoints; ++j) feed(bus, s, j, 0);
  run_tick(s, bus, clock);
  // From tick 1 on joint 2 is silent; the others answer every tick.
  std::uint64_t k = 1;
  for (; k < 30; ++k) {
    for (const int j : {1, 3, 4}) feed(bus, s, j, k);
    const TickResult r = run_tick(s, bus, clock);
    if (r.drives.went_safe > 0) break;
    EXPECT_EQ(s.drive()[1], dds::DriveState::kOk) << "tick " << k;
  }
  // Joint 2's last command arrived 100 µs into sample 0: tick 6 starts 5.9 ms after it.
  EXPECT_EQ(k, 6u);
  EXPECT_EQ(s.drive()[1], dds::DriveState::kSafe);
  for (const int i : {0, 2, 3})
    EXPECT_EQ(s.drive()[static_cast<std::size_t>(i)], dds::DriveState::kOk);
  EXPECT_EQ(s.applied_u()[1], 0.0);  // the zero law
  EXPECT_EQ(s.watchdog_trips()[1], 1u);
  ASSERT_EQ(s.drive_events().size(), 1u);
  EXPECT_EQ(s.drive_events()[0].kind, DriveEvent::Kind::kSafe);
  EXPECT_EQ(s.drive_events()[0].joint, 2);
  EXPECT_EQ(s.drive_events()[0].tick, 6u);
  EXPECT_EQ(s.drive_events()[0].last_command_ns, s.tick_start_ns(0) + 100 * kUs);

  // Two more safe ticks, then joint 2 answers again: the drive leaves its safe law.
  for (++k; k < 9; ++k) {
    for (const int j : {1, 3, 4}) feed(bus, s, j, k);
    EXPECT_EQ(run_tick(s, bus, clock).drives.safe, 1);
  }
  EXPECT_EQ(s.safe_ticks()[1], 3u);
  for (int j = 1; j <= kJoints; ++j) feed(bus, s, j, k);
  const TickResult back = run_tick(s, bus, clock);
  ASSERT_EQ(back.applied.size(), 4u);
  EXPECT_TRUE(back.applied[1].ends_safe);
  EXPECT_FALSE(back.applied[0].ends_safe);
  EXPECT_EQ(s.drive()[1], dds::DriveState::kOk);
  EXPECT_EQ(s.applied_u()[1], volts(2, k));
  ASSERT_EQ(s.drive_events().size(), 2u);
  EXPECT_EQ(s.drive_events()[1].kind, DriveEvent::Kind::kResumed);
  EXPECT_EQ(s.drive_events()[1].u_v, volts(2, k));
  EXPECT_EQ(s.counters().all_safe_ticks, 0u);  // the other joints kept their controller
}

// A plant frozen (SIGSTOP) while it waits for tick 1's commands finds them when it wakes, 2 s
// later, received "now", and then catches up the ticks it missed back to back. The watchdog judges
// the drive in the plant's own ticks too: tick 1's commands hold the drives for 5 ticks (5 ms, the
// watchdog), not for 5 ms of a burst that covers 40 ticks in 0.4 ms (session 8: a frozen plant's
// drives stayed out of their safe law for 591 caught-up ticks). The next command with gains
// resumes a drive whatever its tick (a delayed loop is not a silent one).
TEST(TickSchedulerRealtime, TicksCaughtUpAfterAFreezeAreWatchedInTicksToo) {
  TickScheduler s(realtime_options());  // watchdog 5 ms = 5 T
  FakeTransport bus;
  FakeClock clock;
  s.start(clock.now);
  for (int j = 1; j <= kJoints; ++j) feed(bus, s, j, 0);
  run_tick(s, bus, clock);
  const std::int64_t woke = s.tick_start_ns(1) + 2000 * kMs;
  EXPECT_EQ(s.begin_tick(s.tick_start_ns(1)), 1u);
  const std::array<double, kJoints> thetad{};
  EXPECT_EQ(s.update_drives(s.tick_start_ns(1), thetad).went_safe, 0);
  for (int j = 1; j <= kJoints; ++j)
    EXPECT_EQ(s.on_command(command(j, 1), static_cast<std::uint16_t>(j), woke).verdict,
              CommandVerdict::kApply);
  s.close_sample();
  s.complete_tick(woke + 100 * kUs);
  std::uint64_t safe_at = 0;
  std::uint64_t k = 2;
  for (; k <= 40; ++k) {
    const TickResult r = run_tick(s, bus, clock, woke + static_cast<std::int64_t>(k) * 10 * kUs);
    if (r.drives.went_safe == kJoints && safe_at == 0) safe_at = k;
  }
  EXPECT_EQ(safe_at, 7u);  // 7 − 1 > 5 ticks
  for (std::size_t i = 0; i < kJoints; ++i) {
    EXPECT_EQ(s.drive()[i], dds::DriveState::kSafe) << i;
    EXPECT_EQ(s.watchdog_trips()[i], 1u) << i;
  }
  // Tick 41: joint 3's (late) command of tick 30 resumes its drive; joint 2 stays safe.
  bus.send(3, 30, clock.now);
  const TickResult r = run_tick(s, bus, clock, clock.now + 10 * kUs);
  EXPECT_EQ(r.tick, 41u);
  EXPECT_EQ(r.verdicts, (std::vector<CommandVerdict>{CommandVerdict::kApply}));
  EXPECT_EQ(s.drive()[1], dds::DriveState::kSafe);
  EXPECT_EQ(s.drive()[2], dds::DriveState::kOk);
}

// A loop whose commands all arrive 8 ticks late, one per tick (a delay experiment), is not a
// silent one: the tick-based watchdog counts from the tick a command arrives in, not its own.
TEST(TickSchedulerRealtime, ASteadilyDelayedLoopKeepsItsDrives) {
  TickScheduler s(realtime_options());  // watchdog 5 ms = 5 T
  FakeTransport bus;
  FakeClock clock;
  s.start(clock.now);
  for (std::uint64_t k = 0; k < 40; ++k) {
    if (k >= 8)
      for (int j = 1; j <= kJoints; ++j) bus.send(j, k - 8, s.tick_start_ns(k) + 100 * kUs);
    const TickResult r = run_tick(s, bus, clock);
    if (k >= 8) {
      EXPECT_EQ(r.applied.size(), 4u) << "tick " << k;
    }
  }
  for (std::size_t i = 0; i < kJoints; ++i) {
    EXPECT_EQ(s.drive()[i], dds::DriveState::kOk) << i;
    EXPECT_EQ(s.watchdog_trips()[i], 1u) << i;  // the 8 silent ticks at the start only
  }
}

TEST(TickSchedulerRealtime, DampingLawBrakesTheMotorWithinTheVoltageLimit) {
  TickSchedulerOptions o = realtime_options();
  o.safe_law = SafeLaw::kDamping;
  o.damping_v_s_per_rad = 4.0;
  o.voltage_limit_v = {10.0, 1.0, 10.0, 10.0};
  TickScheduler s(o);
  FakeTransport bus;
  FakeClock clock;
  s.start(clock.now);
  for (int k = 0; k < 7; ++k) run_tick(s, bus, clock);  // nobody answers: all four go safe
  // thetad (run_tick) = {0.5, -0.5, 1.0, 0.0}: u = -4 thetad, joint 2 clamped to its 1 V.
  const std::vector<double> u(s.applied_u().begin(), s.applied_u().end());
  EXPECT_EQ(u, (std::vector<double>{-2.0, 1.0, -4.0, 0.0}));
  EXPECT_GT(s.counters().all_safe_ticks, 0u);
}

TEST(TickSchedulerRealtime, InitialVoltageIsHeldUntilTheFirstCommand) {
  TickSchedulerOptions o = realtime_options();
  o.initial_u = {0.5, -1.5, 2.0, 0.0};
  TickScheduler s(o);
  FakeTransport bus;
  FakeClock clock;
  s.start(clock.now);
  run_tick(s, bus, clock);
  EXPECT_EQ(s.applied_u()[1], -1.5);
  EXPECT_EQ(s.drive()[1], dds::DriveState::kOk);
}

TEST(TickSchedulerRealtime, CommandsWithoutGainsOrStaleOnesDoNotFeedTheWatchdog) {
  TickScheduler s(realtime_options());
  FakeTransport bus;
  FakeClock clock;
  s.start(clock.now);
  for (int j = 1; j <= kJoints; ++j) feed(bus, s, j, 0);
  run_tick(s, bus, clock);
  // Joint 1 repeats tick 0 (stale), joint 3 answers without gains, joint 2 on joint 4's topic.
  dds::CommandSample no_gains = command(3, 0, 7.0);
  no_gains.flags = dds::kCommandNoGains;
  for (std::uint64_t k = 1; k < 10; ++k) {
    bus.send(1, 0, s.tick_start_ns(k) + 100 * kUs);
    bus.send(2, k, s.tick_start_ns(k) + 100 * kUs, 4);
    clock.now = s.tick_start_ns(k);
    s.begin_tick(clock.now);
    const std::array<double, kJoints> thetad{};
    s.update_drives(clock.now, thetad);
    no_gains.tick = k;
    const CommandAction a = s.on_command(no_gains, 3, clock.now + 50 * kUs);
    if (s.drive()[2] == dds::DriveState::kSafe)
      EXPECT_EQ(a.verdict, CommandVerdict::kSafeHeld) << "tick " << k;
    else
      EXPECT_EQ(a.verdict, CommandVerdict::kApply) << "tick " << k;
    FakeTransport::Delivery d;
    while (bus.take(clock.now + 200 * kUs, d)) s.on_command(d.c, d.topic, d.receive_ns);
    s.close_sample();
    s.complete_tick(clock.now + 900 * kUs);
  }
  for (std::size_t i = 0; i < kJoints; ++i) EXPECT_EQ(s.drive()[i], dds::DriveState::kSafe) << i;
  EXPECT_EQ(s.applied_u()[2], 0.0);  // the no-gains voltage is not applied while safe
  EXPECT_GT(s.counters().safe_held, 0u);
  EXPECT_EQ(s.counters().foreign, 9u);
  EXPECT_EQ(s.counters().all_safe_ticks, 4u);  // ticks 6..9 (fed 100 µs into sample 0)
}

TEST(TickSchedulerRealtime, NotFiniteOrHugeVoltageIsRefusedAndCountedForItsJoint) {
  TickScheduler s(realtime_options());
  s.start(0);
  s.begin_tick(s.tick_start_ns(0));
  for (const double u : {double(NAN), double(INFINITY), -1000.5, 1e300})
    EXPECT_EQ(s.on_command(command(2, 0, u), 2, s.tick_start_ns(0)).verdict,
              CommandVerdict::kBadValue)
        << u;
  EXPECT_EQ(s.counters().bad_value, 4u);
  EXPECT_EQ(s.refused_per_joint()[1], 4u);
  EXPECT_EQ(s.applied_u()[1], 0.0);
  EXPECT_TRUE(s.on_command(command(2, 0, 1.0), 2, s.tick_start_ns(0)).apply());
}

TEST(TickSchedulerRealtime, ReaderHealthBecomesDriveEventsOnce) {
  TickScheduler s(realtime_options());
  s.start(0);
  s.begin_tick(s.tick_start_ns(0));
  s.on_command_health(1, 3, 111, 0, 0);  // misses before any command: not an event
  EXPECT_TRUE(s.drive_events().empty());
  s.on_command(command(1, 0), 1, s.tick_start_ns(0));
  s.on_command_health(1, 4, 222, 0, 0);
  s.on_command_health(1, 5, 333, 0, 0);  // the same silence: reported once
  s.on_command_health(1, 5, 333, 1, 444);
  s.on_command_health(9, 1, 1, 1, 1);  // no such joint: ignored
  ASSERT_EQ(s.drive_events().size(), 2u);
  EXPECT_EQ(s.drive_events()[0].kind, DriveEvent::Kind::kDeadlineMissed);
  EXPECT_EQ(s.drive_events()[0].at_ns, 222);
  EXPECT_EQ(s.drive_events()[1].kind, DriveEvent::Kind::kWriterLost);
  EXPECT_EQ(s.drive_events()[1].at_ns, 444);
  EXPECT_EQ(s.deadline_misses_per_joint()[0], 5u);
  EXPECT_EQ(s.writers_lost_per_joint()[0], 1u);
  EXPECT_EQ(s.drive_event_count(), 2u);
}

// On a loaded machine deadline misses come by the hundred; they fill at most half of the kept
// events, so the events that say what a drive did (here: a lost writer) are still kept.
TEST(TickSchedulerRealtime, DeadlineMissesCannotPushTheSafetyEventsOut) {
  TickScheduler s(realtime_options());
  s.start(0);
  constexpr std::uint64_t kTicks = 3 * TickScheduler::kMaxDriveEvents;
  for (std::uint64_t k = 0; k < kTicks; ++k) {
    const std::int64_t now = s.tick_start_ns(k);
    s.begin_tick(now);
    s.on_command(command(1, k), 1, now + 100 * kUs);
    s.on_command_health(1, k + 1, now + 200 * kUs, 0, 0);  // a miss after each command
    s.close_sample();
    s.complete_tick(now + 900 * kUs);
  }
  s.on_command_health(1, kTicks, 0, 1, 777);
  const auto events = s.drive_events();
  const auto misses = std::count_if(events.begin(), events.end(), [](const DriveEvent& e) {
    return e.kind == DriveEvent::Kind::kDeadlineMissed;
  });
  EXPECT_EQ(static_cast<std::size_t>(misses), TickScheduler::kMaxDeadlineMissEvents);
  ASSERT_FALSE(events.empty());
  EXPECT_EQ(events.back().kind, DriveEvent::Kind::kWriterLost);
  EXPECT_EQ(events.back().at_ns, 777);
  EXPECT_EQ(s.drive_event_count(), kTicks + 1);  // every event counted, kept or not
}

TEST(SafeLaw, ParsesZeroAndDampingAndRefusesOtherValuesNamingTheOption) {
  EXPECT_EQ(parse_safe_law("zero").law, SafeLaw::kZero);
  const SafeLawSpec d = parse_safe_law("damping:0.25");
  EXPECT_EQ(d.law, SafeLaw::kDamping);
  EXPECT_EQ(d.damping_v_s_per_rad, 0.25);
  EXPECT_EQ(describe(d), "damping:0.25");
  EXPECT_EQ(parse_safe_law(describe(d)).damping_v_s_per_rad, 0.25);
  for (const char* bad : {"", "Zero", "damping", "damping:", "damping:-1", "damping:nan",
                          "damping:inf", "damping:1x", "brake"}) {
    try {
      parse_safe_law(bad);
      ADD_FAILURE() << bad << ": accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("--safe-law"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos)
          << e.what();
    }
  }
}

TEST(TickSchedulerRealtime, WakeLatenessAndOverrunsAreRecorded) {
  TickScheduler s(realtime_options());
  FakeTransport bus;
  FakeClock clock;
  s.start(clock.now);
  run_tick(s, bus, clock, s.tick_start_ns(0) + 200 * kUs);
  EXPECT_EQ(s.counters().max_start_lateness_ns, 200 * kUs);
  EXPECT_EQ(s.counters().overruns, 0u);
  run_tick(s, bus, clock, s.tick_start_ns(1) + kT);  // a whole period late: an overrun
  EXPECT_EQ(s.counters().overruns, 1u);
  // 2.5 periods late: the sample's time is already over when it wakes.
  const std::int64_t woke = s.tick_start_ns(2) + 2 * kT + kT / 2;
  const TickResult r = run_tick(s, bus, clock, woke);
  EXPECT_EQ(r.state, TickState::kSampleOver);
  EXPECT_EQ(s.counters().overruns, 2u);
  EXPECT_EQ(s.counters().max_start_lateness_ns, 2 * kT + kT / 2);
  // The schedule stays absolute (no tick is skipped): tick 3 is still more than a period late,
  // tick 4 catches up.
  run_tick(s, bus, clock);
  EXPECT_EQ(s.counters().overruns, 3u);
  run_tick(s, bus, clock);
  EXPECT_EQ(s.counters().overruns, 3u);
  EXPECT_EQ(s.counters().max_start_lateness_ns, 2 * kT + kT / 2);
  EXPECT_EQ(s.counters().ticks_done, 5u);
}

// ---------------------------------------------------------------------------------------------
// Real-time safety: the periodic path allocates nothing.

/// Runs `ticks` ticks with a command of every joint (joint 3 repeating an older tick every 7th
/// tick), a foreign and a repeated one per tick, without any container of the test's own.
void drive(TickScheduler& s, std::uint64_t ticks, const dds::CommandSample (&cmd)[kJoints + 2]) {
  dds::CommandSample c[kJoints + 2];
  std::copy(std::begin(cmd), std::end(cmd), std::begin(c));
  const std::array<double, kJoints> thetad{0.1, 0.2, 0.3, 0.4};
  s.start(0);
  for (std::uint64_t k = 0; k < ticks && !s.done(); ++k) {
    const std::int64_t t0 = s.mode() == PlantMode::kRealtime
                                ? s.tick_start_ns(k)
                                : 1000 * kMs * (static_cast<std::int64_t>(k) + 1);
    s.begin_tick(t0 + 10 * kUs);
    s.update_drives(t0 + 10 * kUs, thetad);
    for (int j = 0; j < kJoints; ++j) {
      c[j].tick = (j == 2 && k % 7 == 3) ? k - 1 : k;
      c[j].u = 0.1 * j;
      s.on_command(c[j], static_cast<std::uint16_t>(j + 1), t0 + 300 * kUs);
    }
    c[kJoints].tick = k;
    s.on_command(c[kJoints], 1, t0 + 400 * kUs);  // foreign
    c[kJoints + 1].tick = k;
    s.on_command(c[kJoints + 1], 2, t0 + 400 * kUs);  // duplicate / stale
    s.set_publish_ns(50 * kUs);
    s.add_physics_ns(40 * kUs);
    if (s.poll(t0 + 500 * kUs) == TickState::kWaiting) s.poll(t0 + kT);
    (void)s.missing_joints();
    s.close_sample();
    s.complete_tick(t0 + kT + 50 * kUs);
  }
  (void)s.physics_ns();
  (void)s.missed_total();
}

TEST(TickSchedulerAllocations, PeriodicPathAllocatesNothing) {
  const dds::CommandSample cmd[kJoints + 2] = {command(1, 0), command(2, 0), command(3, 0),
                                               command(4, 0), command(3, 0), command(2, 0)};
  for (const PlantMode mode : {PlantMode::kLockstep, PlantMode::kRealtime}) {
    TickSchedulerOptions o = realtime_options(2000);
    o.mode = mode;
    TickScheduler s(o);  // allocates its buffers here
    const long before = g_allocations.load();
    drive(s, 2000, cmd);
    EXPECT_EQ(g_allocations.load() - before, 0) << to_string(mode);
    EXPECT_TRUE(s.done()) << to_string(mode);
    EXPECT_GT(s.counters().foreign, 0u);
    EXPECT_GT(s.counters().stale, 0u);
  }
  // Positive control: the counter sees the allocations of a scheduler's construction.
  const long c0 = g_allocations.load();
  { TickScheduler s(realtime_options(10)); }
  EXPECT_GE(g_allocations.load() - c0, 5);
}

}  // namespace
}  // namespace jointnet::plant
