// Pieces every JSON report shares: the builder's parameters and statistics, and the median
// of repeated timings. Reports are written with util::write_file_atomically.
#pragma once

#include "core/build.h"
#include "util/resource_usage.h"

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace app {

nlohmann::json params_json(const sbvh::BuildParams& params);
nlohmann::json stats_json(const sbvh::BuildStats& stats);

double median(std::vector<double> values);

// One timed (or warm-up) repetition: its wall and CPU time, involuntary context switches, and
// the machine's steal and foreign CPU time over it (util/resource_usage.h).
nlohmann::json usage_json(const util::UsageDelta& usage, bool warmup);

}  // namespace app
