#include "jointnet/node/options.hpp"

#include <exception>
#include <iostream>
#include <string>

#include "jointnet/error.hpp"

namespace jointnet::node {

dds::ParticipantOptions NodeOptions::participant(const std::string& name,
                                                 const std::string& default_profile) const {
  dds::ParticipantOptions p{name, dds::resolve_domain(domain), qos_file,
                            profile.empty() ? default_profile : profile};
  p.qos_variant = qos_variant;
  p.impairment = impairment;
  p.lower_event_thread = dds_event_low;
  if (!secure.empty())
    p.security = dds::security_files(
        secure, secure_identity.empty() ? dds::default_identity(name) : secure_identity);
  return p;
}

std::vector<std::string> NodeOptions::to_args() const {
  std::vector<std::string> v;
  if (domain) v.insert(v.end(), {"--domain", std::to_string(*domain)});
  if (!qos_file.empty()) v.insert(v.end(), {"--qos-file", qos_file});
  if (!profile.empty()) v.insert(v.end(), {"--profile", profile});
  if (!qos_variant.empty()) v.insert(v.end(), {"--qos-variant", qos_variant});
  if (!impair.empty()) v.insert(v.end(), {"--impair", impair});
  if (realtime.rt_priority > 0)
    v.insert(v.end(), {"--rt-priority", std::to_string(realtime.rt_priority)});
  if (!realtime.cpus.empty()) v.insert(v.end(), {"--cpus", realtime.cpus});
  if (realtime.mlockall) v.emplace_back("--mlockall");
  if (dds_event_low) v.insert(v.end(), {"--dds-event-thread", "low"});
  if (quiet) v.emplace_back("--quiet");
  if (!secure.empty())  // absolute: a child may run in another folder
    v.insert(v.end(), {"--secure", std::filesystem::absolute(secure).string()});
  return v;
}

void add_secure_options(CLI::App& app, NodeOptions& o) {
  app.add_option("--secure", o.secure,
                 "DDS-Security: use the CA, certificate, key, governance and permissions of this "
                 "`jointnet security init` directory")
      ->check(CLI::ExistingDirectory);
  app.add_option("--secure-identity", o.secure_identity,
                 "with --secure: the identity of the directory to use (default: the node's role, "
                 "e.g. agent2, plant, designer)");
}

CLI::Validator domain_id_validator() {
  return CLI::Validator(
      [](std::string& value) -> std::string {
        int d = -1;
        try {
          std::size_t used = 0;
          d = std::stoi(value, &used);
          if (used != value.size()) return "'" + value + "' is not an integer";
        } catch (const std::exception&) {
          return "'" + value + "' is not an integer";
        }
        try {
          dds::resolve_domain(d);  // the one range check, and its message
        } catch (const ConfigError& e) {
          return e.what();
        }
        return {};
      },
      "INT in [0 - " + std::to_string(dds::kMaxDomainId) + "]");
}

void add_node_options(CLI::App& app, NodeOptions& o, const std::string& profile_help,
                      NodeFlags flags) {
  app.add_option("--domain", o.domain, "DDS domain id (default $JOINTNET_DOMAIN, else 0)")
      ->check(domain_id_validator());
  app.add_option("--qos-file", o.qos_file,
                 "QoS profile XML (default $JOINTNET_QOS_FILE, else share/jointnet/qos/"
                 "jointnet_qos.xml of the installation or build tree)");
  app.add_option("--profile", o.profile,
                 "participant profile of the QoS file (default " + profile_help + ")");
  if (flags.loop) {
    app.add_option("--qos-variant", o.qos_variant,
                   "loop QoS of the state/command endpoints: reliable (default), best_effort, "
                   "datasharing or datasharing_best_effort")
        ->check(CLI::IsMember(
            {"", "reliable", "best_effort", "datasharing", "datasharing_best_effort"}));
    app.add_option_function<std::string>(
           "--impair",
           [&o](const std::string& text) {
             o.impairment = dds::parse_impairment(text, "--impair");  // throws naming the key
             o.impair = text;
           },
           "inject delay/jitter/loss into this node's readers, e.g. "
           "delay=2ms,jitter=0.5ms,loss=1%[,dist=normal][,seed=N][,order=free][,topic=state]")
        ->check(CLI::Validator(
            [](std::string& text) {
              try {
                dds::parse_impairment(text, "--impair");
                return std::string();
              } catch (const std::exception& e) {
                return std::string(e.what());
              }
            },
            "SPEC"));
  }
  if (flags.realtime) {
    app.add_option("--rt-priority", o.realtime.rt_priority,
                   "SCHED_FIFO priority 1..99 for this process (0: off); reported, not fatal "
                   "if refused")
        ->check(CLI::Range(0, 99));
    app.add_option("--cpus", o.realtime.cpus, "CPU affinity list, e.g. 0 or 0,1 or 0-1")
        ->check(CLI::Validator(
            [](std::string& list) {
              try {
                parse_cpu_list(list);
                return std::string();
              } catch (const std::exception& e) {
                return std::string(e.what());
              }
            },
            "CPU LIST"));
    app.add_flag("--mlockall", o.realtime.mlockall,
                 "lock all memory (mlockall); reported if refused");
    app.add_option_function<std::string>(
           "--dds-event-thread", [&o](const std::string& s) { o.dds_event_low = s == "low"; },
           "keep (the default) or low: Fast DDS's event thread (its timers) at nice 19, so that "
           "it yields the CPU to the loop's threads (a shorter lockstep tick on an otherwise "
           "idle machine; beside other busy processes it can stall the loop, and a peer that "
           "leaves can make this node abort in a Fast DDS 2.9 race; no effect under "
           "--rt-priority)")
        ->check(CLI::IsMember({"keep", "low"}));
  }
  if (flags.quiet) app.add_flag("--quiet", o.quiet, "log only warnings and errors");
  add_secure_options(app, o);
}

std::optional<int> parse_command_line(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
    return std::nullopt;
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help or the error
    return rc == 0 ? 0 : to_int(ExitCode::kUsage);
  }
}

int run_main(const char* program, const std::function<int()>& body) noexcept {
  try {
    return body();
  } catch (const Error& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return to_int(e.exit_code());
  } catch (const std::exception& e) {
    std::cerr << program << ": error: " << e.what() << "\n";
    return to_int(ExitCode::kError);
  } catch (...) {
    std::cerr << program << ": error: unknown exception\n";
    return to_int(ExitCode::kError);
  }
}

}  // namespace jointnet::node
