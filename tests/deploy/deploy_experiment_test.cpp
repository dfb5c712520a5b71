// Experiment schedules: the paper's sequence, built-ins, and custom YAML with its rejections.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <fstream>
#include <numbers>

#include "jointnet/deploy/experiments/experiment.hpp"
#include "jointnet/error.hpp"

namespace jointnet::deploy {
namespace {

using ::testing::HasSubstr;

TEST(PaperExperiment, StepsEachJointInTurnThenSines) {
  const auto e = make_experiment("paper", 4, 1e-3);
  ASSERT_EQ(e.phases.size(), 5u);
  EXPECT_DOUBLE_EQ(e.duration_s(), 4 * (kSettleS + 4.0) + kSettleS + 5.0);
  for (int j = 1; j <= 4; ++j) {
    const auto& p = e.phases[static_cast<std::size_t>(j - 1)];
    EXPECT_EQ(p.name, "step_j" + std::to_string(j));
    EXPECT_EQ(p.ticks(1e-3), static_cast<std::uint64_t>((kSettleS + 4.0) * 1000));
    ASSERT_EQ(p.references.size(), 4u);
    // Only joint j steps, 10 degrees, after the settle time; the others hold home.
    for (int i = 1; i <= 4; ++i) {
      const auto& r = p.references[static_cast<std::size_t>(i - 1)];
      const auto k0 = static_cast<std::uint64_t>(kSettleS * 1000);
      EXPECT_DOUBLE_EQ(agents::reference_at(r, k0 - 1), 0.0);
      EXPECT_NEAR(agents::reference_at(r, k0), i == j ? kPaperAmplitudeRad : 0.0, 1e-15);
    }
    ASSERT_EQ(p.windows.size(), 1u);
    EXPECT_EQ(p.windows[0].joint, j);
    EXPECT_DOUBLE_EQ(p.windows[0].from_s, kSettleS);
  }
  // Sines: joint 1 sin, joint 2 10 deg (1 - cos), both continuous at their start.
  const auto& s = e.phases[4];
  const auto k0 = static_cast<std::uint64_t>(kSettleS * 1000);
  EXPECT_NEAR(agents::reference_at(s.references[0], k0), 0.0, 1e-15);
  EXPECT_NEAR(agents::reference_at(s.references[1], k0), 0.0, 1e-15);
  EXPECT_NEAR(agents::reference_at(s.references[0], k0 + 250), kPaperAmplitudeRad, 1e-9);
  EXPECT_NEAR(agents::reference_at(s.references[1], k0 + 500), 2 * kPaperAmplitudeRad, 1e-9);
  ASSERT_EQ(s.windows.size(), 4u);
  EXPECT_EQ(s.windows[1].label, "cosine");
  EXPECT_EQ(s.windows[2].label, "sine");
}

TEST(BuiltinExperiments, StepAndSine) {
  const auto s = make_experiment("step", 2, 1e-3, 4.0, 0.01745);
  ASSERT_EQ(s.phases.size(), 1u);
  EXPECT_DOUBLE_EQ(s.duration_s(), 4.0);
  EXPECT_NEAR(agents::reference_at(s.phases[0].references[1], 3600), 0.01745, 1e-15);
  EXPECT_EQ(s.phases[0].windows.size(), 2u);
  const auto w = make_experiment("sine", 3, 1e-3);
  EXPECT_EQ(w.phases[0].windows.size(), 3u);
  EXPECT_THROW(make_experiment("bogus", 4, 1e-3), jointnet::ConfigError);
  EXPECT_THROW(make_experiment("step", 4, 1e-3, 2.2), jointnet::ConfigError);
  EXPECT_THROW(make_experiment("step", 4, 1e-3, 0.0, std::nan("")), jointnet::ConfigError);
}

std::filesystem::path write(const std::string& text) {
  static int n = 0;
  const auto p =
      std::filesystem::temp_directory_path() /
      ("jointnet_exp_" + std::to_string(::getpid()) + "_" + std::to_string(n++) + ".yaml");
  std::ofstream(p) << text;
  return p;
}

TEST(CustomExperiment, LoadsPhasesReferencesAndWindows) {
  const auto p = write(R"(experiment: my_test
phases:
  - name: small_step
    duration_s: 3
    references:
      - {joint: 2, kind: step, start_s: 1.0, amplitude_rad: 0.05}
    analyze:
      - {joint: 2, kind: step, from_s: 1.0, step_rad: 0.05}
  - duration_s: 2
    references:
      - {joint: 1, kind: sine, amplitude_rad: 0.02, frequency_hz: 2}
)");
  const auto e = load_experiment(p, 4, 1e-3);
  EXPECT_EQ(e.name, "my_test");
  ASSERT_EQ(e.phases.size(), 2u);
  EXPECT_NEAR(agents::reference_at(e.phases[0].references[1], 1500), 0.05, 1e-15);
  EXPECT_DOUBLE_EQ(agents::reference_at(e.phases[0].references[0], 1500), 0.0);
  ASSERT_EQ(e.phases[0].windows.size(), 1u);
  EXPECT_DOUBLE_EQ(e.phases[0].windows[0].to_s, 3.0);
  EXPECT_EQ(e.phases[1].name, "phase2");
  EXPECT_NEAR(agents::reference_at(e.phases[1].references[0], 125), 0.02, 1e-12);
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
  const std::string head = "phases:\n  - duration_s: 3\n    references:\n      - ";
  expect_rejected(head + "{joint: 5, kind: hold}\n", {"phases[0].references[0].joint", "1..4"});
  expect_rejected(head + "{joint: 1, kind: ramp}\n", {"phases[0].references[0].kind", "ramp"});
  expect_rejected(head + "{joint: 1, kind: sine}\n", {"frequency_hz"});
  expect_rejected(head + "{joint: 1, kind: step, start_s: 9}\n", {"start_s", "duration_s"});
  expect_rejected(head + "{joint: 1, kind: step, amplitude_rad: .inf}\n",
                  {"amplitude_rad", "not finite"});
  expect_rejected(head + "{joint: 1, kind: step, amplitud_rad: 1}\n",
                  {"amplitud_rad", "unknown field"});
  expect_rejected("phases:\n  - duration_s: .nan\n", {"phases[0].duration_s", "not finite"});
  expect_rejected("phases: []\n", {"phases", "non-empty"});
  expect_rejected("phases:\n  - duration_s: 3\nbogus: 1\n", {"bogus", "unknown field"});
  expect_rejected(
      "phases:\n  - duration_s: 3\n    analyze: [{joint: 1, kind: step, from_s: 1, to_s: 9, "
      "step_rad: 1}]\n",
      {"phases[0].analyze[0]", "to_s <= duration_s"});
}

}  // namespace
// `jointnet run --experiment step --duration 3` (issue 12): a 1 s step window for a joint that
// settles in 0.92 s by its design fails `settled` in a third to a half of realtime runs; the run
// warns, naming the option, its value and the duration that would do.
TEST(ShortStepWindows, AWindowTooShortForTheDesignedSettlingTimeIsNamedWithTheDurationNeeded) {
  const std::vector<double> settling = {0.5, 0.92, 0.3, std::nan("")};  // joint 4: no figure
  const auto three = make_experiment("step", 4, 1e-3, 3.0);
  const auto short_windows = short_step_windows(three, settling);
  ASSERT_EQ(short_windows.size(), 1u);  // joints 1 (needs 0.72 s) and 3 fit; 4 has no figure
  EXPECT_EQ(short_windows[0].joint, 2);
  EXPECT_DOUBLE_EQ(short_windows[0].window_s, 1.0);
  EXPECT_NEAR(short_windows[0].needed_window_s, kStepWindowMargin * 0.92 / 0.9, 1e-12);
  const std::string w = describe_short_step_windows(short_windows, "--duration 3", true);
  EXPECT_THAT(w, HasSubstr("--duration 3: the step window of phase step is 1 s"));
  EXPECT_THAT(w, HasSubstr("joint 2 settles (2 %) in 0.92 s"));
  // kSettleS + 1.3 * 0.92 / 0.9 = 3.33 s, rounded up to half a second.
  EXPECT_THAT(w, HasSubstr("give --duration 3.5 or more"));
  // Long enough: nothing to say.
  EXPECT_TRUE(short_step_windows(make_experiment("step", 4, 1e-3, 3.5), settling).empty());
  EXPECT_TRUE(short_step_windows(make_experiment("step", 4, 1e-3), settling).empty());
  // Sine windows are not step windows; a file names its own window.
  EXPECT_TRUE(short_step_windows(make_experiment("sine", 4, 1e-3, 3.0), settling).empty());
  EXPECT_THAT(describe_short_step_windows(short_windows, "exp.yaml", false),
              HasSubstr("exp.yaml: the step window of phase step is 1 s"));
  EXPECT_THAT(describe_short_step_windows(short_windows, "exp.yaml", false),
              HasSubstr("make the window at least 1.33 s long"));
  EXPECT_EQ(describe_short_step_windows({}, "--duration 3", true), "");
}

}  // namespace jointnet::deploy
