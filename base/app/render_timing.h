// How `sbvh render` times the renderer and measures its error: one warm-up render, then the
// median of the timed repetitions (the first run pays for kernel compilation and paging in);
// and the convergence ladder of spp 1, 2, 4, ... against a cached high-spp reference.
#pragma once

#include "render/ao_types.h"
#include "render/camera.h"
#include "render/gpu_bvh.h"
#include "render/opencl_renderer.h"

#include <nlohmann/json.hpp>

#include <functional>
#include <memory>
#include <string>

namespace app {

// Any renderer behind one call, so that the timing and convergence loops are written once.
struct AoRenderer {
    std::unique_ptr<rt::OpenClRenderer> cl;  // null: the CPU reference (or `host`)
    const rt::GpuBvh* bvh = nullptr;
    int cpu_threads = 0;
    // A renderer outside the project (tools/embree's Embree tracer), used when set; timed on
    // the host clock like the CPU reference.
    std::function<rt::AoImage(const rt::CameraRays&, const rt::AoParams&)> host;

    // Without a device the host clock stands for both times.
    rt::AoImage render(const rt::CameraRays& camera, const rt::AoParams& params, double& kernel_ms, double& wall_ms);
};

// One warm-up render, then `reps` timed ones; writes their times, medians, ray counts, rays
// per second, whether every rep reproduced the warm-up's pixels, the pixels' hash and mean
// value into `out`, and returns the last image.
rt::AoImage time_renders(AoRenderer& renderer, const rt::CameraRays& camera, const rt::AoParams& params, int reps,
                         nlohmann::json& out);

// The reference's samples per pixel must be at least this many times the ladder's largest,
// so that the reference's own noise (its RMSE falls as 1/sqrt(spp)) stays a quarter of the
// smallest error measured against it.
constexpr int kReferenceToLadder = 16;

// The reference image for `params` at ref_spp samples (its own random stream), read from
// cache_dir when a render with the same inputs is cached there, else rendered and cached;
// then time_renders for spp 1, 2, 4, ... up to max_spp (at most ref_spp / kReferenceToLadder),
// each with its RMSE and maximum error against the reference. Writes out["reference"] and
// out["convergence"]; returns the reference image. Prints one line per step unless quiet.
rt::AoImage convergence_ladder(AoRenderer& renderer, const rt::CameraRays& camera, const rt::AoParams& params,
                               int ref_spp, int max_spp, int reps, const std::string& cache_dir,
                               const std::string& scene_name, const sbvh::TriangleSoup& triangles, bool quiet,
                               nlohmann::json& out);

}  // namespace app
