#include "jointnet/dds/teardown.hpp"

#include <unistd.h>

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "jointnet/error.hpp"

namespace jointnet::dds {

namespace {

std::atomic<long long> limit_ms{2000};

/// The watchdog's state: allocated once and never freed, so the detached thread never touches a
/// destroyed object, even while static destructors run at exit.
struct Watchdog {
  std::mutex mutex;
  std::condition_variable changed;
  int depth = 0;            ///< guards alive
  std::uint64_t epoch = 0;  ///< outermost guards begun so far
  std::chrono::steady_clock::time_point since;

  Watchdog() {
    std::thread([this] { watch(); }).detach();
  }

  [[noreturn]] static void give_up(long long ms) noexcept {
    char line[512];
    const int n = std::snprintf(
        line, sizeof line,
        "[jointnet] error: deleting a DDS entity has not finished after %lld ms: Fast DDS's "
        "teardown hung (most likely Fast DDS 2.9's deadlock between a leaving peer's removal and "
        "its lease check, eProsima/Fast-DDS#6502); the process ends now with status %d\n",
        ms, to_int(ExitCode::kTeardownHung));
    if (n > 0) (void)!::write(STDERR_FILENO, line, static_cast<std::size_t>(n));
    ::_exit(to_int(ExitCode::kTeardownHung));
  }

  void watch() {
    std::unique_lock lock(mutex);
    for (;;) {
      changed.wait(lock, [&] { return depth > 0; });
      const std::uint64_t watched = epoch;
      const long long ms = limit_ms.load();
      const auto deadline = since + std::chrono::milliseconds(ms);
      if (!changed.wait_until(lock, deadline, [&] { return depth == 0 || epoch != watched; }))
        give_up(ms);
    }
  }
};

Watchdog& watchdog() {
  static Watchdog* w = new Watchdog;  // never deleted: see Watchdog
  return *w;
}

}  // namespace

std::chrono::milliseconds teardown_limit() noexcept {
  return std::chrono::milliseconds(limit_ms.load());
}

void set_teardown_limit(std::chrono::milliseconds limit) {
  if (limit.count() <= 0)
    throw std::invalid_argument("teardown limit must be positive, not " +
                                std::to_string(limit.count()) + " ms");
  limit_ms.store(limit.count());
}

TeardownGuard::TeardownGuard() {
  Watchdog& w = watchdog();
  {
    std::lock_guard lock(w.mutex);
    if (w.depth++ == 0) {
      w.since = std::chrono::steady_clock::now();
      ++w.epoch;
    }
  }
  w.changed.notify_all();
}

TeardownGuard::~TeardownGuard() {
  Watchdog& w = watchdog();
  {
    std::lock_guard lock(w.mutex);
    --w.depth;
  }
  w.changed.notify_all();
}

}  // namespace jointnet::dds
