// Embree's own BVH and traversal over the same triangles, tracing the rays of the project's
// renderer (render/ao_math.h: the same primary rays, AO origins and sample directions as the
// OpenCL kernel and the CPU reference): the CPU ceiling the OpenCL renderer is compared with.
#pragma once

#include "core/triangle.h"
#include "render/ao_types.h"
#include "render/camera.h"
#include "tools/embree/device.h"

#include <cstdint>
#include <vector>

namespace embree_tool {

class AoScene {
public:
    // The finite triangles of `soup` times 2^scale_exp (render/framing.h: exact), as one
    // triangle geometry in a scene committed with RTC_BUILD_QUALITY_HIGH (Embree's spatial
    // split builder) and default scene flags (no RTC_SCENE_FLAG_ROBUST: the fast path a user
    // would take).
    AoScene(const Device& device, const sbvh::TriangleSoup& soup, int scale_exp);
    ~AoScene();
    AoScene(const AoScene&) = delete;
    AoScene& operator=(const AoScene&) = delete;

    double commit_ms() const { return commit_ms_; }  // rtcCommitScene
    uint64_t skipped() const { return skipped_; }    // non-finite triangles left out

    // The image rt::render_cpu gives for these rays, traced with rtcIntersect1 and
    // rtcOccluded1 on `threads` std::threads (rows handed out one at a time).
    rt::AoImage render(const rt::CameraRays& camera, const rt::AoParams& params, int threads) const;

private:
    RTCScene scene_ = nullptr;
    std::vector<sbvh::Triangle> triangles_;  // by Embree's primID, in render units
    uint64_t skipped_ = 0;
    double commit_ms_ = 0;
};

}  // namespace embree_tool
