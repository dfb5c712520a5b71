#pragma once
/// What every jointnet node shares on its command line, parsed in one place: the DDS domain, the
/// QoS file and participant profile, the loop QoS variant, the impairment shim, the real-time
/// settings and the log level. A node's own options struct holds one NodeOptions; the launcher
/// fills one and passes it to each child with to_args(), so a setting reaches a child process on
/// its command line (never through the environment).
///
/// Environment variables are read only as user-facing defaults: $JOINTNET_DOMAIN (the domain
/// when --domain is absent), $JOINTNET_QOS_FILE (the QoS file when --qos-file is absent). jointnet
/// never sets them.

#include <CLI/CLI.hpp>

#include <optional>
#include <string>
#include <vector>

#include "jointnet/dds/impairment.hpp"
#include "jointnet/dds/participant.hpp"
#include "jointnet/node/log.hpp"
#include "jointnet/node/realtime.hpp"

namespace jointnet::node {

struct NodeOptions {
  std::optional<int> domain;  ///< --domain; else $JOINTNET_DOMAIN, else 0
  std::string qos_file;       ///< --qos-file; else $JOINTNET_QOS_FILE, else share/jointnet/qos
  std::string profile;        ///< --profile; empty: the node's default participant profile
  /// --qos-variant: loop QoS variant of the state/command endpoints ("" or "reliable": the
  /// default profiles; best_effort, datasharing, datasharing_best_effort).
  std::string qos_variant;
  std::string impair;              ///< --impair as given ("" = off); parsed into `impairment`
  dds::ImpairmentSpec impairment;  ///< parsed from `impair` by add_node_options' callback
  RealtimeOptions realtime;        ///< --rt-priority, --cpus, --mlockall
  /// --dds-event-thread low: lower Fast DDS's event thread of the node's participant
  /// (dds/event_thread.hpp); false (keep, the default): left as Fast DDS starts it.
  bool dds_event_low = false;
  bool quiet = false;  ///< --quiet: warnings and errors only
  /// --secure DIR: DDS-Security with the files of a `jointnet security init` directory (empty:
  /// off). Passed on to children (to_args); each uses its own identity there.
  std::string secure;
  /// --secure-identity: the identity of DIR to use (empty: dds::default_identity of the
  /// participant's name). Not passed on to children.
  std::string secure_identity;

  /// The log level these options ask for (kWarn with --quiet, else kInfo).
  LogLevel log_level() const noexcept { return quiet ? LogLevel::kWarn : LogLevel::kInfo; }
  /// The participant of a node named `name` (e.g. "jointnet-agent-2"): the resolved domain, the
  /// QoS file, the profile (or `default_profile`), the variant and the impairment. Throws
  /// ConfigError on a bad $JOINTNET_DOMAIN.
  dds::ParticipantOptions participant(
      const std::string& name,
      const std::string& default_profile = dds::kDefaultParticipantProfile) const;
  /// The command-line flags that give a child node these options (only the ones that are set).
  std::vector<std::string> to_args() const;
};

/// Which shared flags a program offers (a client such as `jointnet swap` has no loop, so no
/// --qos-variant, --impair or real-time settings).
struct NodeFlags {
  bool loop = true;      ///< --qos-variant and --impair
  bool realtime = true;  ///< --rt-priority, --cpus, --mlockall, --dds-event-thread
  bool quiet = true;     ///< --quiet
};

/// The --domain check of every command: an integer that dds::resolve_domain accepts (0..
/// dds::kMaxDomainId), else resolve_domain's message (which says why 232 is refused).
CLI::Validator domain_id_validator();

/// Adds the shared flags to `app`, filling `options`; a bad value (domain out of range, a bad
/// --impair spec or CPU list) is a parse error that names the flag and the value.
/// `profile_help`: what the node's --profile defaults to.
void add_node_options(CLI::App& app, NodeOptions& options,
                      const std::string& profile_help = dds::kDefaultParticipantProfile,
                      NodeFlags flags = {});

/// Adds --secure DIR and --secure-identity NAME (part of add_node_options; for programs that
/// declare their other shared flags themselves, e.g. `jointnet run`). A DIR that is not a
/// directory is a parse error naming --secure.
void add_secure_options(CLI::App& app, NodeOptions& options);

/// Parses the command line. Returns nullopt to go on, or the exit code to return at once: 0
/// after --help (printed), ExitCode::kUsage after a bad command line (CLI11's message printed,
/// naming the flag and the value).
std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv);

/// Runs a node's main body: calls `body()` and returns its exit code; maps a thrown
/// jointnet::Error to its exit code and any other exception to ExitCode::kError, printing
/// "<program>: error: <what>" on stderr. For every executable's main().
int run_main(const char* program, const std::function<int()>& body) noexcept;

}  // namespace jointnet::node
