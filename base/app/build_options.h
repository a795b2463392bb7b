// Builder parameters as command-line options, shared by every subcommand that builds a tree.
#pragma once

#include "app/tuning.h"
#include "core/build.h"

#include <CLI/CLI.hpp>

namespace app {

inline void add_build_options(CLI::App* cmd, sbvh::BuildParams& p) {
    cmd->add_option("--threads", p.threads, "Threads for the OpenMP variants (ignored by NoOpenMP)")
        ->check(CLI::Range(1, 4096))->capture_default_str();
    // Limited here to what the spatial split search supports, so that a report's value is
    // the one the build used.
    cmd->add_option("--bins", p.spatial_bins, "Spatial split bins per axis")
        ->check(CLI::Range(sbvh::kMinSpatialBins, sbvh::kMaxSpatialBins))->capture_default_str();
    cmd->add_option("--alpha", p.alpha, "Spatial split overlap threshold, fraction of A(root)")
        ->check(CLI::NonNegativeNumber)->capture_default_str();
    cmd->add_option("--min-leaf", p.min_leaf, "Always a leaf at or below this many references")
        ->check(CLI::Range(1u, 1u << 20))->capture_default_str();
    cmd->add_option("--max-leaf", p.max_leaf, "Never a leaf above this many references")
        ->check(CLI::Range(1u, 1u << 20))->capture_default_str();
    cmd->add_option("--max-depth", p.max_depth, "Depth at which nodes become leaves")
        ->check(CLI::Range(1u, 1024u))->capture_default_str();
    cmd->add_option("--slack", p.slack, "Extra reference room for duplicates, fraction of triangles")
        ->check(CLI::Range(0.0, 64.0))->capture_default_str();
    cmd->add_option("--traversal-cost", p.traversal_cost, "SAH traversal cost Ct")
        ->check(CLI::PositiveNumber)->capture_default_str();
    cmd->add_option("--intersection-cost", p.intersection_cost, "SAH intersection cost Ci")
        ->check(CLI::PositiveNumber)->capture_default_str();
    // The future variants' parameters, from the environment (app/tuning.h), before any build.
    cmd->parse_complete_callback([&p] { apply_tuning(p); });
}

}  // namespace app
