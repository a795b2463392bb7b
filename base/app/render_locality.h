// The `locality` object of `sbvh render --locality`'s report (see locality/replay.h).
#pragma once

#include "locality/replay.h"

#include <nlohmann/json.hpp>

namespace app {

nlohmann::json locality_json(const locality::LocalityReport& report);

}  // namespace app
