#pragma once
/// Test and launcher helper: clean the shared-memory files Fast DDS leaves in /dev/shm when a
/// process is killed.

#include <string>
#include <vector>

namespace jointnet::dds {

/// Runs `fastdds shm clean`, which removes the /dev/shm/fastrtps_* segments and port files that no
/// live process holds (a live participant's files are kept, so it is safe while other tests run).
/// The tool is found on $PATH and, being a python3 script, run with /usr/bin/python3 when that
/// exists (Debian's interpreter for Debian's fastdds-tools), without a shell. Returns true if the
/// tool ran and exited 0. Never throws.
bool clean_shm() noexcept;

/// Holds, while it lives, the lock files of the shared-memory ports of DDS domain `domain` that a
/// dead process left behind (its `fastrtps_port<N>_el` file exists and no live process locks
/// it), so that a participant created meanwhile cannot take those port numbers and Fast DDS
/// moves it to a free one. Why (issue 12): in Fast DDS 2.9.1 a process that still sends to a
/// port keeps its mapping of the port's segment; when the port's owner was SIGKILLed while its
/// listener was processing a message (not waiting), nothing ever marks the port broken, so when a
/// restarted process takes the same port number (Fast DDS removes the dead port and creates a
/// new segment) every earlier sender keeps writing into the dead segment: the restarted process
/// gets nothing over shared memory (upstream fix: Fast DDS 2.9.2, "Improved shm listener status
/// update mechanism", #3700). The dead files stay (`fastdds shm clean` removes them), so later
/// participants avoid those numbers too. Never throws; a file it cannot lock is skipped.
class DeadShmPortGuard {
 public:
  explicit DeadShmPortGuard(int domain) noexcept;
  ~DeadShmPortGuard();
  DeadShmPortGuard(const DeadShmPortGuard&) = delete;
  DeadShmPortGuard& operator=(const DeadShmPortGuard&) = delete;
  /// The port numbers held.
  const std::vector<int>& ports() const noexcept { return ports_; }

 private:
  std::vector<int> fds_;
  std::vector<int> ports_;
};

/// Removes the shared-memory port files of DDS domain `domain` (ports 7400 + 250 d .. + 249)
/// that no live process holds: for each such port, `fastrtps_port<N>` (the segment),
/// `fastrtps_port<N>_el` / `_sl` (its exclusive / shared reader lock) and
/// `sem.fastrtps_port<N>_mutex`. A port whose `_el` or `_sl` file a live process locks is kept;
/// the locks are held while the port's files are removed. Why (issue 12): Fast DDS 2.9 removes a
/// port's segment only when the last process that opened it closes it, so when a sender is
/// SIGKILLed the segment (and its mutex) stays after its reader has gone and removed its `_el`
/// lock, and clean_shm(), which looks only at lock files, never removes it. Only for a caller that
/// owns the domain (a test's own domain, after its processes are gone): a participant of another
/// process created meanwhile on the same domain could lose a port. Returns the number of files
/// removed. Never throws.
int remove_dead_domain_shm(int domain) noexcept;

/// Number of /dev/shm entries whose name starts with "fastrtps_" (for tests that check cleanup).
int count_shm_files() noexcept;

}  // namespace jointnet::dds
