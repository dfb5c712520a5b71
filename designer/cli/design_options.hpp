#pragma once
/// The design options of every command that designs gains (`jointnet design`, `run`, `swap`,
/// `bench delay`, `bench latency`, and `jointnet-designer`'s design now): one helper, so that each
/// command takes the same names, help and checks (the library jointnet::design_options).

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "jointnet/designer/gain_source.hpp"

namespace jointnet::designer {

/// Adds to `cmd`, filling `choice`:
///   METHOD_NAMES lmi|structured-h2  (`method_names` as CLI11 takes them, e.g. "--design-method"
///                                    or "--method,--design-method"; the error names the first)
///   --h2-start auto|lmi|per-joint-lqr
///   --design-delay D                 (samples, 0..200)
///   --design-with-estimator
///   --no-link-velocity
/// A bad value is a usage error naming the option and the value; the options that need
/// structured-h2 are checked against the method by designer::design_options_for when the command
/// designs. Returns the options added (for `excludes`, e.g. with `--gains`).
std::vector<CLI::Option*> add_design_options(CLI::App& cmd, DesignChoice& choice,
                                             const std::string& method_names = "--design-method");

}  // namespace jointnet::designer
