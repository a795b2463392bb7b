// The builder parameters of the variants beyond the paper (BuildParams::task_cutoff,
// parallel_top, spatial_first, serial_bottom, node_chunk) come from the environment, so that
// one binary can be swept over them (the sweep's spec V@VALUE), or else from the defaults its
// variant's series declares ("# Tunable: VAR=VALUE" and "# Setting: VAR=VALUE ...", compiled
// into the binary: variant_default_setting()).
#pragma once

#include "core/build.h"

namespace app {

// Throws std::invalid_argument naming the variable and its text when a value is not a
// non-negative integer below 2^32 (or "auto" for SBVH_PARALLEL_TOP).
void apply_tuning(sbvh::BuildParams& p);

}  // namespace app
