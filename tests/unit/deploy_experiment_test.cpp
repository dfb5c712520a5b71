// Experiment schedules: the paper's sequence, built-ins, and custom YAML with its rejections.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <unistd.h>

#include "jointnet/deploy/experiment.hpp"

namespace jointnet::deploy {
namespace {

using ::testing::HasSubstr;

TEST(PaperExperiment, StepsEachJointInTurnThenSines) {
  const auto e = make_experiment("paper", 4, 1e-3);
  EXPECT_DOUBLE_EQ(e.duration_s, 21.0);
  EXPECT_EQ(e.ticks(), 21000u);
  ASSERT_EQ(e.schedule.size(), 4u);
  // Joint 1 steps at 0.5 s, is home again during joint 2's step, then follows a 1 Hz sine.
  EXPECT_DOUBLE_EQ(schedule_at(e.schedule[0], 499), 0.0);
  EXPECT_NEAR(schedule_at(e.schedule[0], 500), kPaperAmplitudeRad, 1e-15);
  EXPECT_NEAR(schedule_at(e.schedule[0], 3999), kPaperAmplitudeRad, 1e-15);
  EXPECT_DOUBLE_EQ(schedule_at(e.schedule[0], 4000), 0.0);
  EXPECT_DOUBLE_EQ(schedule_at(e.schedule[1], 4499), 0.0);
  EXPECT_NEAR(schedule_at(e.schedule[1], 4500), kPaperAmplitudeRad, 1e-15);
  // Only one joint is away from home during each step phase.
  for (std::uint64_t k = 0; k < 16000; k += 7) {
    int moved = 0;
    for (const auto& s : e.schedule) moved += schedule_at(s, k) != 0.0;
    ASSERT_LE(moved, 1) << "tick " << k;
  }
  // Sines from 16.5 s: joint 1 sin, joint 2 10°(1 − cos), both continuous at the start.
  const std::uint64_t s0 = 16500;
  EXPECT_NEAR(schedule_at(e.schedule[0], s0), 0.0, 1e-15);
  EXPECT_NEAR(schedule_at(e.schedule[1], s0), 0.0, 1e-15);
  EXPECT_NEAR(schedule_at(e.schedule[0], s0 + 250), kPaperAmplitudeRad, 1e-9);  // quarter period
  EXPECT_NEAR(schedule_at(e.schedule[1], s0 + 500), 2 * kPaperAmplitudeRad, 1e-9);  // half period
  // One step and one sine window per joint.
  ASSERT_EQ(e.windows.size(), 8u);
  EXPECT_EQ(e.windows[1].joint, 2);
  EXPECT_DOUBLE_EQ(e.windows[1].from_s, 4.5);
  EXPECT_EQ(e.windows[5].label, "cosine");
}

TEST(BuiltinExperiments, StepAndSine) {
  const auto s = make_experiment("step", 2, 1e-3, 2.0, 0.01745);
  EXPECT_DOUBLE_EQ(s.duration_s, 2.0);
  EXPECT_NEAR(schedule_at(s.schedule[1], 600), 0.01745, 1e-15);
  const auto w = make_experiment("sine", 3, 1e-3);
  EXPECT_EQ(w.windows.size(), 3u);
  EXPECT_THROW(make_experiment("bogus", 4, 1e-3), std::invalid_argument);
}

std::filesystem::path write(const std::string& text) {
  static int n = 0;
  const auto p = std::filesystem::temp_directory_path() /
                 ("jointnet_exp_" + std::to_string(::getpid()) + "_" + std::to_string(n++) + ".yaml");
  std::ofstream(p) << text;
  return p;
}

TEST(CustomExperiment, LoadsSegmentsAndWindows) {
  const auto p = write(R"(experiment: my_test
duration_s: 3
joints:
  - joint: 2
    segments:
      - {kind: step, start_s: 0.5, amplitude_rad: 0.05}
      - {kind: hold, start_s: 2.0}
analyze:
  - {joint: 2, kind: step, from_s: 0.5, to_s: 2.0, step_rad: 0.05}
)");
  const auto e = load_experiment(p, 4, 1e-3);
  EXPECT_EQ(e.name, "my_test");
  EXPECT_NEAR(schedule_at(e.schedule[1], 1000), 0.05, 1e-15);
  EXPECT_DOUBLE_EQ(schedule_at(e.schedule[1], 2000), 0.0);
  EXPECT_DOUBLE_EQ(schedule_at(e.schedule[0], 1000), 0.0);
  ASSERT_EQ(e.windows.size(), 1u);
  std::filesystem::remove(p);
}

void expect_rejected(const std::string& text, const std::vector<std::string>& parts) {
  const auto p = write(text);
  try {
    (void)load_experiment(p, 4, 1e-3);
    FAIL() << "accepted a bad experiment";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr(p.string()));
    for (const auto& s : parts) EXPECT_THAT(e.what(), HasSubstr(s));
  }
  std::filesystem::remove(p);
}

TEST(CustomExperiment, Rejections) {
  expect_rejected("duration_s: 3\njoints: [{joint: 5, segments: []}]\n", {"joints[0].joint", "1..4"});
  expect_rejected("duration_s: 3\njoints: [{joint: 1, segments: [{kind: ramp, start_s: 0}]}]\n",
                  {"joints[0].segments[0].kind", "ramp"});
  expect_rejected("duration_s: 3\njoints: [{joint: 1, segments: [{kind: sine, start_s: 0}]}]\n",
                  {"frequency_hz"});
  expect_rejected("duration_s: .nan\njoints: []\n", {"duration_s", "not finite"});
  expect_rejected("duration_s: 3\njoints: []\nbogus: 1\n", {"bogus", "unknown field"});
  expect_rejected("duration_s: 3\njoints: [{joint: 1, segments: [{kind: step, start_s: 9}]}]\n",
                  {"start_s", "duration_s"});
  expect_rejected("duration_s: 3\njoints: []\nanalyze: [{joint: 1, kind: step, from_s: 1, to_s: 9, step_rad: 1}]\n",
                  {"analyze[0]", "to_s <= duration_s"});
}

}  // namespace
}  // namespace jointnet::deploy
