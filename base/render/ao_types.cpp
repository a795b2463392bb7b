#include "render/ao_types.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <stdexcept>
#include <string>
#include <thread>

namespace rt {

void validate(const AoParams& p) {
    constexpr int kMaxSide = 16384;
    if (p.width <= 0 || p.height <= 0 || p.width > kMaxSide || p.height > kMaxSide)
        throw std::runtime_error("render: image size " + std::to_string(p.width) + "x" + std::to_string(p.height) +
                                 " must be between 1x1 and 16384x16384");
    if (p.spp < 1 || p.spp > (1 << 20))
        throw std::runtime_error("render: samples per pixel " + std::to_string(p.spp) + " must be in [1, 1048576]");
    if (!(std::isfinite(p.radius) && p.radius > 0.0f))
        throw std::runtime_error("render: AO radius " + std::to_string(p.radius) + " must be finite and positive");
    if (!(std::isfinite(p.eps_floor) && p.eps_floor >= 0.0f))
        throw std::runtime_error("render: offset floor must be finite and non-negative");
    if (!std::isfinite(p.background)) throw std::runtime_error("render: background must be finite");
}

AoImage render_rows(const AoParams& p, int threads, const std::function<int(int x, int y, uint32_t pixel)>& open_rays) {
    validate(p);
    AoImage out;
    out.width = p.width;
    out.height = p.height;
    out.pixels.assign(size_t(p.width) * size_t(p.height), p.background);
    std::vector<uint8_t> hit_mask(out.pixels.size(), 0);
    std::atomic<int> next_row{0};
    const auto work = [&] {
        for (int y = next_row++; y < p.height; y = next_row++) {
            for (int x = 0; x < p.width; ++x) {
                const uint32_t pixel = uint32_t(y) * uint32_t(p.width) + uint32_t(x);
                const int open = open_rays(x, y, pixel);
                if (open < 0) continue;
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
