// rtcBuildBVH over the project's triangles with Embree's high-quality settings, and its
// result as the project's binary sbvh::Tree, so that our SAH, shape, hashes and verifier
// judge it like any variant's tree.
//
// High quality means spatial splits: the build primitive array gets room beyond one entry per
// triangle (params.slack, as our builder's reference pool), and the split callback clips the
// triangle with the base builder's own split_reference (base/sbvh/reference.h), so both
// builders cut triangles the same conservative way. Embree writes its nodes through our
// callbacks into its thread-local allocator; the conversion into sbvh::Tree happens after.
#pragma once

#include "core/build.h"
#include "core/tree.h"
#include "core/triangle.h"
#include "tools/embree/device.h"
#include "util/resource_usage.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <vector>

namespace embree_tool {

struct BuildTimes {
    double build_ms = 0;    // what is reported as the build: primitive array + rtcBuildBVH
    double prims_ms = 0;    // of it: the build primitive array from the triangles
    double convert_ms = 0;  // not in build_ms: Embree's nodes into an sbvh::Tree
    util::UsageDelta usage; // over build_ms's interval only
};

class BvhBuilder {
public:
    // Uses params' costs, min_leaf, max_leaf (at most 32, Embree's limit), max_depth and
    // slack; spatial_bins and alpha are our builder's and mean nothing to Embree.
    BvhBuilder(const Device& device, const sbvh::TriangleSoup& triangles, const sbvh::BuildParams& params);
    ~BvhBuilder();
    BvhBuilder(const BvhBuilder&) = delete;
    BvhBuilder& operator=(const BvhBuilder&) = delete;

    // One build from scratch (a fresh RTCBVH), then its conversion; returns the tree.
    sbvh::Tree build(BuildTimes& times);

    uint64_t triangles() const { return triangles_.size(); }
    uint64_t skipped() const { return triangles_.size() - valid_; }
    uint64_t capacity() const { return capacity_; }
    // Pieces of one triangle that Embree left in the same leaf, merged into one reference
    // (the tree format has each triangle at most once per leaf); summed over the last build.
    uint64_t merged_duplicates() const { return merged_; }

    // The settings handed to rtcBuildBVH, for the report.
    nlohmann::json describe() const;

private:
    sbvh::Tree convert(const void* root);

    const Device& device_;
    const sbvh::TriangleSoup& triangles_;
    sbvh::BuildParams params_;
    uint64_t valid_ = 0, capacity_ = 0, merged_ = 0;
    RTCBVH bvh_ = nullptr;
};

// The BuildStats our builder would report for `tree`, as far as Embree's result tells:
// split counts are unknown (the report writes them as null).
sbvh::BuildStats tree_stats(const sbvh::Tree& tree, const BvhBuilder& builder, const sbvh::BuildParams& params);

}  // namespace embree_tool
