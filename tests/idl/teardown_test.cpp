// The teardown watchdog (jointnet/dds/teardown.hpp): a DDS deletion that hangs ends the process
// with ExitCode::kTeardownHung and a line that says why; deletions that end in time, one after
// the other or nested, are left alone. Each case runs in a death-test child (a hung deletion
// ends its process). DDS domain 91.
#include "jointnet/dds/teardown.hpp"

#include <chrono>
#include <cstdlib>
#include <stdexcept>
#include <thread>

#include <gtest/gtest.h>

#include "jointnet/dds/participant.hpp"
#include "jointnet/dds/shm_cleanup.hpp"
#include "jointnet/error.hpp"

namespace {

using namespace std::chrono_literals;
using jointnet::ExitCode;
using jointnet::to_int;
using namespace jointnet::dds;

class TeardownDeathTest : public ::testing::Test {
 protected:
  void SetUp() override { GTEST_FLAG_SET(death_test_style, "threadsafe"); }
};

TEST_F(TeardownDeathTest, AHungDeletionEndsTheProcessWithItsOwnStatusAndSaysWhy) {
  EXPECT_EXIT(
      {
        set_teardown_limit(100ms);
        TeardownGuard deleting;            // a deletion that never returns
        std::this_thread::sleep_for(10s);  // far beyond the limit
        std::_Exit(0);                     // not reached if the watchdog works
      },
      ::testing::ExitedWithCode(to_int(ExitCode::kTeardownHung)),
      "deleting a DDS entity has not finished after 100 ms: Fast DDS's teardown hung.*"
      "eProsima/Fast-DDS#6502.*status 10");
}

TEST_F(TeardownDeathTest, DeletionsThatEndInTimeAreLeftAlone) {
  EXPECT_EXIT(
      {
        set_teardown_limit(200ms);
        for (int i = 0; i < 3; ++i) {  // three deletions of 150 ms, back to back: 450 ms in all
          TeardownGuard deleting;
          std::this_thread::sleep_for(150ms);
        }
        {
          TeardownGuard outer;  // nested guards count from the outermost
          std::this_thread::sleep_for(50ms);
          TeardownGuard inner;
          std::this_thread::sleep_for(100ms);
        }
        std::this_thread::sleep_for(600ms);  // no guard left: nothing may fire
        std::_Exit(0);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST_F(TeardownDeathTest, ANestedDeletionIsTimedFromTheOutermost) {
  EXPECT_EXIT(
      {
        set_teardown_limit(200ms);
        TeardownGuard outer;
        for (int i = 0; i < 10; ++i) {  // short inner deletions do not restart the clock
          TeardownGuard inner;
          std::this_thread::sleep_for(50ms);
        }
        std::_Exit(0);
      },
      ::testing::ExitedWithCode(to_int(ExitCode::kTeardownHung)), "after 200 ms");
}

// Real Fast DDS entities: a participant with a writer and a matched reader of another one are
// deleted well inside the limit, and every guard they took was released (the process lives on
// after them for more than the limit).
TEST_F(TeardownDeathTest, RealEntitiesAreDeletedInTimeAndReleaseTheirGuards) {
  EXPECT_EXIT(
      {
        set_teardown_limit(1000ms);
        {
          Participant pub({"jointnet-test-teardown-pub", 91, "", kDefaultParticipantProfile});
          Participant sub({"jointnet-test-teardown-sub", 91, "", kDefaultParticipantProfile});
          Writer<StateTopic> w(pub, JointTopic{1});
          Reader<StateTopic> r(sub, JointTopic{1});
          if (!w.wait_for_matched(1, 10s) || !r.wait_for_matched(1, 10s)) std::_Exit(3);
        }
        clean_shm();
        std::this_thread::sleep_for(1500ms);
        std::_Exit(0);
      },
      ::testing::ExitedWithCode(0), "");
}

TEST(Teardown, ALimitThatIsNotPositiveIsRefused) {
  const auto before = teardown_limit();
  EXPECT_EQ(before, 2000ms);  // the default, below the launcher's 3 s stop grace
  try {
    set_teardown_limit(0ms);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "teardown limit must be positive, not 0 ms");
  }
  EXPECT_THROW(set_teardown_limit(-5ms), std::invalid_argument);
  EXPECT_EQ(teardown_limit(), before);
}

}  // namespace
