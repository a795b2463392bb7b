// Pieces every JSON report shares: the builder's statistics and the median of repeated
// timings (the parameters: app/build_command.h). Reports are written with util::write_file_atomically.
#pragma once

#include "core/build.h"
#include "core/verify.h"
#include "util/resource_usage.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace app {

nlohmann::json stats_json(const sbvh::BuildStats& stats);

double median(std::vector<double> values);

// One timed (or warm-up) repetition: its wall and CPU time, involuntary context switches, and
// the machine's steal and foreign CPU time over it (util/resource_usage.h).
nlohmann::json usage_json(const util::UsageDelta& usage, bool warmup);

// The tree's structural and node-order hash (core/tree_hash.h), as reports print them.
struct TreeHashes {
    std::string structure, order;
};
TreeHashes tree_hashes(const sbvh::Tree& tree);

// What every build report says of its tree: its hashes, and the verifier's verdict when
// `check` is given.
void add_tree_fields(nlohmann::json& j, const TreeHashes& hashes, const sbvh::VerifyReport* check);

// "\r  rep 2/3: 123.4 ms" on stderr while a command repeats its builds.
void print_rep_progress(int index, int warmup, int total, double ms);

}  // namespace app
