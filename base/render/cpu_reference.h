// The CPU reference tracer: the kernel's rays and queries in C++ over the same GpuBvh
// (render/traversal.h), with the tests of core/intersect.h, so that an OpenCL image can be
// checked pixel by pixel and an OpenCL hit ray by ray.
#pragma once

#include "render/ao_types.h"
#include "render/gpu_bvh.h"
#include "render/traversal.h"
#include "core/intersect.h"

#include <cstdint>
#include <vector>

namespace rt {

// Closest hit in (ray.tmin, ray.tmax), ties to the smallest triangle id.
RayHit closest_hit(const GpuBvh& bvh, const sbvh::Ray& ray);

// Any hit in (ray.tmin, ray.tmax).
bool occluded(const GpuBvh& bvh, const sbvh::Ray& ray);

// The image the kernel renders, on `threads` std::threads (0: hardware concurrency).
AoImage render_cpu(const GpuBvh& bvh, const CameraRays& camera, const AoParams& params, int threads = 0);

}  // namespace rt
