#pragma once
/// Fast DDS 2.9's event thread, one per participant, made to yield the CPU to the loop.
///
/// Every DomainParticipant of Fast DDS 2.9 runs one "event" thread (ResourceEvent) that fires its
/// timers: heartbeats, acknack and nack-suppression delays, the participant's announcements and
/// every Reader's deadline. It is woken (ResourceEvent::notify) each time one of those timers is
/// restarted, and a reliable writer restarts one per matched reader for every sample, a Reader
/// with a deadline one per sample. In a lockstep tick that is several wake-ups of a thread whose
/// work can wait a few microseconds, competing for the same 2 cores with the receive threads
/// that carry the loop. Lowered to nice 19 (measured in bench/RESULTS.md, "Fast DDS's event
/// thread lowered"), the 4-joint lockstep tick was about 0.75x without real-time priority on an
/// otherwise idle machine; the timers still fire, a little later, when a core is free.
///
/// Not done by default anywhere (a node's --dds-event-thread, `jointnet run --dds-event-thread`),
/// for two reasons measured here:
///  - The event thread holds locks the loop's threads need (Fast DDS's timer queue, a writer's or
///    a reader's mutex), and other threads wait for its work. At nice 19 beside other CPU-bound
///    processes it is preempted for milliseconds at a time (priority inversion): beside two
///    CPU-bound processes a realtime run missed 1.6-1.9x the commands it missed with the thread
///    left alone (at nice 5 as at 19), and the lockstep tick's p99 doubled.
///  - It widens a race in Fast DDS 2.9 that aborts the process (Debian's build keeps its asserts)
///    when a peer participant leaves: the lease check of that peer (a timer of the event thread,
///    every lease period, 1 s in our profiles) may pass its timer's state change before
///    PDP::remove_remote_participant cancels it, then take the PDP mutex after the removal has
///    cleared the peer's proxy, and assert in PDP::check_remote_participant_liveliness that the
///    peer's GUID is known (PDP.cpp:1140 in 2.9.1; the same code is in Fast DDS's master). A
///    thread at nice 19 preempted between those two steps stays off the CPU for milliseconds,
///    the whole removal fits in that gap. `jointnet run --mode lockstep` lowered it by default in
///    session 9, and an agent aborted so at the end of a run in CI (the plant left first).
///    Beside two CPU-bound processes, 2 lockstep runs of 60 aborted so with it lowered, none of
///    60 with it kept (bench/RESULTS.md, bench/event_thread_abort.sh).
///
/// Only a thread under SCHED_OTHER (or SCHED_BATCH) is lowered. Under a real-time policy (a
/// node's --rt-priority) the thread is kept. Tried at SCHED_FIFO 1 beside SCHED_FIFO 50 loop
/// threads: lowered by hand 0.6 s after the start, the lockstep tick was 0.8x (6 runs); lowered
/// from the participant's creation, in all three starts tried an agent's Fast DDS flow-controller
/// thread (FlowControllerImpl::run: a loop of try_lock on a writer's mutex) spun at 100 % of a
/// core at SCHED_FIFO 50, while the event thread, which held that mutex, waited runnable at
/// priority 1 on the same core; with the kernel's real-time throttling off the machine stalled
/// until they were killed (perf with --call-graph dwarf, the loop pinned to one core).

/// Fast DDS 2.9 has no setting for its threads' priorities (thread settings came in later
/// versions), so the thread is found from outside: the threads a participant's creation started
/// (/proc/self/task before and after) that then wait on a process-private futex with a timeout
/// (/proc/self/task/TID/syscall). Fast DDS starts the event thread before any receive thread
/// (RTPSParticipantImpl's constructor); receive threads wait in recvfrom, shared-memory ones on
/// process-shared futexes, the log thread without a timeout. Shared-memory profiles also start a
/// watchdog thread that waits so (once per process); lowering it too is harmless.

#include <sys/types.h>

#include <chrono>
#include <string>
#include <vector>

namespace jointnet::dds {

/// The nice value of a lowered event thread under SCHED_OTHER.
inline constexpr int kLoweredEventThreadNice = 19;

/// What lower_event_threads() found and did.
struct EventThreadReport {
  std::vector<pid_t> tids;  ///< the event thread(s) lowered to kLoweredEventThreadNice; empty: none
  std::string note;         ///< why nothing (or not everything) was changed
  /// One line, e.g. "DDS event thread 1234: nice 19" or "DDS event thread: left alone (...)".
  std::string describe() const;
};

/// The thread ids of this process (/proc/self/task), ascending; empty if it cannot be read.
std::vector<pid_t> process_threads();

/// True if thread `tid` of this process is blocked in a timed wait on a process-private futex
/// (FUTEX_WAIT_BITSET with a timeout, as std::condition_variable::wait_until and wait_for are),
/// from /proc/self/task/TID/syscall. False if it runs, waits otherwise, or the file cannot be
/// read.
bool in_timed_private_futex_wait(pid_t tid);

/// Finds the threads started since `before` (process_threads() taken before a participant was
/// created) that are in a timed private futex wait, and gives those under SCHED_OTHER or
/// SCHED_BATCH nice kLoweredEventThreadNice (a real-time one is kept, with a note). A started
/// thread may not have reached its wait yet: looks again every millisecond for up to `patience`.
/// Never throws: a thread it cannot change (gone, not permitted) is reported in the note.
EventThreadReport lower_event_threads(
    const std::vector<pid_t>& before,
    std::chrono::milliseconds patience = std::chrono::milliseconds(50));

}  // namespace jointnet::dds
