#include "render/cpu_reference.h"

#include <algorithm>
#include <atomic>
#include <thread>

namespace rt {

RayHit closest_hit(const GpuBvh& bvh, const sbvh::Ray& ray) {
    NoFetchWatch none;
    return closest_hit_watched(bvh, ray, none);
}

bool occluded(const GpuBvh& bvh, const sbvh::Ray& ray) {
    NoFetchWatch none;
    return occluded_watched(bvh, ray, none);
}

AoImage render_cpu(const GpuBvh& bvh, const CameraRays& cam, const AoParams& p, int threads) {
    validate(p);
    AoImage out;
    out.width = p.width;
    out.height = p.height;
    out.pixels.assign(size_t(p.width) * size_t(p.height), p.background);
    std::vector<uint8_t> hit_mask(out.pixels.size(), 0);

    std::atomic<int> next_row{0};
    const auto work = [&] {
        NoFetchWatch none;
        for (int y = next_row++; y < p.height; y = next_row++) {
            for (int x = 0; x < p.width; ++x) {
                const uint32_t pixel = uint32_t(y) * uint32_t(p.width) + uint32_t(x);
                const PrimaryHit primary = trace_primary(bvh, cam, p, x, y, none);
                if (!primary.hit) continue;
                int open = 0;
                for (int s = 0; s < p.spp; ++s)
                    if (trace_ao_sample(bvh, primary, p, pixel, s, none)) ++open;
                out.pixels[pixel] = float(open) / float(p.spp);
                hit_mask[pixel] = 1;
            }
        }
    };
    int n = threads > 0 ? threads : int(std::max(1u, std::thread::hardware_concurrency()));
    n = std::min(n, p.height);
    std::vector<std::thread> pool;
    for (int i = 1; i < n; ++i) pool.emplace_back(work);
    work();
    for (std::thread& t : pool) t.join();
    for (uint8_t h : hit_mask) out.primary_hits += h;
    out.rays = uint64_t(out.pixels.size()) + out.primary_hits * uint64_t(p.spp);
    return out;
}

}  // namespace rt
