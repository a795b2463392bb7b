#include "tools/embree/ao.h"

#include "render/ao_math.h"
#include "util/stopwatch.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace embree_tool {

AoScene::AoScene(const Device& device, const sbvh::TriangleSoup& soup, int scale_exp) {
    triangles_.reserve(soup.size());
    for (const sbvh::Triangle& t : soup) {
        if (!t.is_finite()) continue;
        sbvh::Triangle s;
        for (int k = 0; k < 3; ++k)
            s.v[k] = {std::ldexp(t.v[k].x, scale_exp), std::ldexp(t.v[k].y, scale_exp), std::ldexp(t.v[k].z, scale_exp)};
        triangles_.push_back(s);
    }
    skipped_ = soup.size() - triangles_.size();

    scene_ = rtcNewScene(device.get());
    device.check("rtcNewScene");
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
    if (!triangles_.empty()) {
        RTCGeometry geom = rtcNewGeometry(device.get(), RTC_GEOMETRY_TYPE_TRIANGLE);
        rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
        const size_t n = triangles_.size();
        auto* v = static_cast<float*>(
            rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), 3 * n));
        auto* idx = static_cast<uint32_t*>(
            rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), n));
        device.check("rtcSetNewGeometryBuffer");
        for (size_t i = 0; i < n; ++i)
            for (int k = 0; k < 3; ++k) {
                v[9 * i + 3 * k + 0] = triangles_[i].v[k].x;
                v[9 * i + 3 * k + 1] = triangles_[i].v[k].y;
                v[9 * i + 3 * k + 2] = triangles_[i].v[k].z;
                idx[3 * i + k] = uint32_t(3 * i + k);
            }
        rtcCommitGeometry(geom);
        rtcAttachGeometry(scene_, geom);
        rtcReleaseGeometry(geom);
        device.check("triangle geometry");
    }
    const util::Stopwatch clock;
    rtcCommitScene(scene_);
    commit_ms_ = clock.ms();
    device.check("rtcCommitScene");
}

AoScene::~AoScene() {
    if (scene_) rtcReleaseScene(scene_);
}

rt::AoImage AoScene::render(const rt::CameraRays& cam, const rt::AoParams& p, int threads) const {
    return rt::render_rows(p, std::max(1, threads), [&](int x, int y, uint32_t pixel) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        const glm::vec3 dir = rt::primary_direction(cam, x, y);
        RTCRayHit rh{};
        rh.ray.org_x = cam.origin.x;
        rh.ray.org_y = cam.origin.y;
        rh.ray.org_z = cam.origin.z;
        rh.ray.dir_x = dir.x;
        rh.ray.dir_y = dir.y;
        rh.ray.dir_z = dir.z;
        rh.ray.tnear = 0.0f;
        rh.ray.tfar = std::numeric_limits<float>::infinity();
        rh.ray.mask = ~0u;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene_, &ctx, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return -1;
        // From here on the reference's own maths (render/traversal.h: trace_primary,
        // trace_ao_sample), on Embree's hit.
        const sbvh::Triangle& tri = triangles_[rh.hit.primID];
        const glm::vec3 n = rt::facing_normal(tri.v[0], tri.v[1], tri.v[2], dir);
        const glm::vec3 org = rt::offset_origin(cam.origin, dir, rh.ray.tfar, n, p.eps_floor);
        int open = 0;
        for (int s = 0; s < p.spp; ++s) {
            uint32_t state = rt::sample_state(pixel, uint32_t(s), p.seed);
            const glm::vec3 d = rt::cosine_direction(n, &state);
            RTCRay r{};
            r.org_x = org.x;
            r.org_y = org.y;
            r.org_z = org.z;
            r.dir_x = d.x;
            r.dir_y = d.y;
            r.dir_z = d.z;
            r.tnear = 0.0f;
            r.tfar = p.radius;
            r.mask = ~0u;
            rtcOccluded1(scene_, &ctx, &r);
            if (r.tfar >= 0.0f) ++open;  // Embree sets tfar to -inf on a hit
        }
        return open;
    });
}

}  // namespace embree_tool
