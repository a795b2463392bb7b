// The locality replay: the rays of one AO render (same camera, seed, spp) traced by the CPU
// reference's traversal (render/traversal.h) over the renderer's memory layout, every node,
// leaf and triangle read fed through cache models. Rays are replayed in the kernel's order:
// work-groups row by row, their work-items row by row, each work-item's primary packet and
// then each hit pixel's AO packets (render/ao_types.h); work-group g reads through L1 unit
// g % units of each configuration. Single-threaded and exact, so the same tree and rays give
// the same counts, bit for bit, with any compiler.
#pragma once

#include "locality/cache_model.h"
#include "locality/layout.h"
#include "render/ao_types.h"
#include "render/camera.h"
#include "render/gpu_bvh.h"

#include <cstdint>
#include <vector>

namespace locality {

struct CacheResult {
    CacheConfig config;
    uint64_t l1_accesses = 0, l1_misses = 0;  // line reads
    uint64_t l2_accesses = 0, l2_misses = 0;
    double lines_per_packet = 0.0;            // distinct lines a packet's rays read, mean
};

struct LocalityReport {
    uint64_t rays = 0, packets = 0, primary_hits = 0;
    uint64_t node_fetches = 0, leaf_fetches = 0, triangle_fetches = 0;
    LayoutMeasures layout;
    std::vector<CacheResult> caches;  // one per configuration, in the order given
};

// Where the replay puts the three arrays: nodes at 0, leaves and then triangles each at the
// next multiple of this, like separate page-aligned buffers.
constexpr uint64_t kBufferAlignment = 4096;

// `local_x` x `local_y`: the work-group size in work-items (sbvh render --local-size).
LocalityReport replay_locality(const rt::GpuBvh& bvh, const rt::CameraRays& camera, const rt::AoParams& params,
                               int local_x, int local_y, const std::vector<CacheConfig>& configs);

}  // namespace locality
