#pragma once
/// A bound on how long deleting a DDS entity may take, for Fast DDS 2.9's teardown deadlock.
///
/// Fast DDS 2.9 can deadlock while a participant's entities are deleted and a peer leaves at the
/// same time (eProsima/Fast-DDS#6502, open upstream; seen in jointnet's 32-agent bench): a
/// receive thread that removes the leaving peer holds the discovery (PDP) mutex and waits, in
/// `ResourceEvent::unregister_timer`, for the event thread to go idle; the event thread is in
/// that peer's lease check, waiting for the same mutex; and the thread deleting a DataWriter
/// waits for the event thread too. Nothing wakes any of them: the process hangs in its
/// destructors after its work is done, and whoever waits for it hangs too.
///
/// Every jointnet::dds Writer, Reader and Participant deletes its Fast DDS entity inside a
/// TeardownGuard. If a deletion is still running teardown_limit() after it began, the process
/// writes one line to stderr that says so and ends at once with ExitCode::kTeardownHung (10),
/// without the rest of its destructors. The launcher reports that status as a warning, not as a
/// failed node: a node only deletes its entities once its results are published.

#include <chrono>

namespace jointnet::dds {

/// How long one deletion may take (default 2 s: below the launcher's 3 s stop grace, far above
/// the few milliseconds a deletion takes).
std::chrono::milliseconds teardown_limit() noexcept;
/// Sets it (tests). A limit of zero or less is refused (std::invalid_argument).
void set_teardown_limit(std::chrono::milliseconds limit);

/// Marks a deletion of Fast DDS entities as in progress for its lifetime. Nested guards count
/// from the outermost. The first guard starts a watchdog thread that lives until the process
/// ends (nothing else runs it; it sleeps while no guard exists).
class TeardownGuard {
 public:
  TeardownGuard();
  ~TeardownGuard();
  TeardownGuard(const TeardownGuard&) = delete;
  TeardownGuard& operator=(const TeardownGuard&) = delete;
};

}  // namespace jointnet::dds
