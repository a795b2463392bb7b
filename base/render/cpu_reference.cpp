#include "render/cpu_reference.h"

namespace rt {

RayHit closest_hit(const GpuBvh& bvh, const sbvh::Ray& ray) {
    NoFetchWatch none;
    return traverse<Query::Closest>(bvh, ray, none);
}

bool occluded(const GpuBvh& bvh, const sbvh::Ray& ray) {
    NoFetchWatch none;
    return traverse<Query::Any>(bvh, ray, none).hit;
}

AoImage render_cpu(const GpuBvh& bvh, const CameraRays& cam, const AoParams& p, int threads) {
    return render_rows(p, threads, [&](int x, int y, uint32_t pixel) {
        NoFetchWatch none;
        const PrimaryHit primary = trace_primary(bvh, cam, p, x, y, none);
        if (!primary.hit) return -1;
        int open = 0;
        for (int s = 0; s < p.spp; ++s)
            if (trace_ao_sample(bvh, primary, p, pixel, s, none)) ++open;
        return open;
    });
}

}  // namespace rt
