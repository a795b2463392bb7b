// The builder's parameters as command-line options, shared by every subcommand that builds a
// tree: the paper's parameters (sbvh::BuildParams) and the tunables of the code that patches
// beyond the paper add (sbvh::Tunable), one option each.
#pragma once

#include "core/build.h"

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace app {

// The paper's parameters, by option and by the key the JSON reports give them.
struct ParamOption {
    const char* option;    // "--bins"
    const char* json_key;  // "spatial_bins"
};
const std::vector<ParamOption>& param_options();

// Adds param_options() and one option per tunable to `cmd`, each filling `p`. `refused` names
// options of param_options() that the builder cannot honour: they stay out of the help, and
// giving one is an error that names it and `builder`.
void add_build_options(CLI::App* cmd, sbvh::BuildParams& p, const std::vector<sbvh::Tunable>& tunables,
                       const std::vector<std::string>& refused = {}, const std::string& builder = "");

// "node-chunk" -> "node_chunk": a tunable's key in the JSON reports.
std::string json_key(const sbvh::Tunable& t);

}  // namespace app
