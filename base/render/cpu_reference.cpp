#include "render/cpu_reference.h"

#include "render/ao_math.h"

#include <algorithm>
#include <atomic>
#include <limits>
#include <thread>

namespace rt {
namespace {

// Same slack as the kernel's CULL_SCALE: nodes and triangles are tested against the best
// hit times this, so that ties are resolved by triangle id whatever the visiting order.
constexpr float kCullScale = 1.0f + 0x1p-18f;

glm::vec3 vec(const float v[3]) { return glm::vec3(v[0], v[1], v[2]); }

struct Traversal {
    const GpuBvh& bvh;
    glm::vec3 org, inv_dir;
    float tmin;
    sbvh::WatertightRay wray;

    Traversal(const GpuBvh& b, const sbvh::Ray& ray)
        : bvh(b), org(ray.org), inv_dir(1.0f / ray.dir.x, 1.0f / ray.dir.y, 1.0f / ray.dir.z), tmin(ray.tmin),
          wray(ray) {}

    // Child `side` of node n.
    bool box(const GpuNode& n, int side, float tmax, float& t_entry) const {
        const float* lo = n.lo + 3 * side;
        const float* hi = n.hi + 3 * side;
        return sbvh::intersect_box(vec(lo), vec(hi), org, inv_dir, tmin, tmax, t_entry);
    }

    bool triangle(const GpuTriangle& tri, float tmax, float& t) const {
        float u, v;
        return sbvh::intersect_triangle(wray, vec(tri.v0), vec(tri.v1), vec(tri.v2), tmax, t, u, v);
    }
};

}  // namespace

RayHit closest_hit(const GpuBvh& bvh, const sbvh::Ray& ray) {
    const Traversal tr(bvh, ray);
    RayHit best;
    float best_t = ray.tmax;
    uint32_t best_id = std::numeric_limits<uint32_t>::max();
    thread_local std::vector<std::pair<int32_t, float>> stack;
    stack.clear();
    int32_t cur = 0;
    for (;;) {
        if (cur >= 0) {
            const GpuNode& n = bvh.nodes[size_t(cur)];
            const float limit = best_t * kCullScale;
            float t0 = 0.0f, t1 = 0.0f;
            const bool h0 = tr.box(n, 0, limit, t0);
            const bool h1 = tr.box(n, 1, limit, t1);
            int32_t c0 = n.child0, c1 = n.child1;
            if (h0 && h1) {
                if (t1 < t0) {
                    std::swap(c0, c1);
                    std::swap(t0, t1);
                }
                stack.emplace_back(c1, t1);
                cur = c0;
                continue;
            }
            if (h0 || h1) {
                cur = h0 ? c0 : c1;
                continue;
            }
        } else {
            const GpuLeaf& leaf = bvh.leaves[size_t(~cur)];
            for (uint32_t i = leaf.first; i < leaf.first + leaf.count; ++i) {
                const GpuTriangle& tri = bvh.triangles[i];
                float t = 0.0f;
                if (tr.triangle(tri, best_t * kCullScale, t) && t < ray.tmax &&
                    (t < best_t || (t == best_t && tri.id < best_id))) {
                    best_t = t;
                    best_id = tri.id;
                    best.hit = true;
                    best.t = t;
                    best.triangle = tri.id;
                    best.slot = i;
                }
            }
        }
        bool found = false;
        while (!stack.empty()) {
            const auto [node, t_entry] = stack.back();
            stack.pop_back();
            if (t_entry <= best_t * kCullScale) {
                cur = node;
                found = true;
                break;
            }
        }
        if (!found) break;
    }
    return best;
}

bool occluded(const GpuBvh& bvh, const sbvh::Ray& ray) {
    const Traversal tr(bvh, ray);
    thread_local std::vector<int32_t> stack;
    stack.clear();
    int32_t cur = 0;
    for (;;) {
        if (cur >= 0) {
            const GpuNode& n = bvh.nodes[size_t(cur)];
            float t0 = 0.0f, t1 = 0.0f;
            const bool h0 = tr.box(n, 0, ray.tmax, t0);
            const bool h1 = tr.box(n, 1, ray.tmax, t1);
            int32_t c0 = n.child0, c1 = n.child1;
            if (h0 && h1) {
                if (t1 < t0) std::swap(c0, c1);
                stack.push_back(c1);
                cur = c0;
                continue;
            }
            if (h0 || h1) {
                cur = h0 ? c0 : c1;
                continue;
            }
        } else {
            const GpuLeaf& leaf = bvh.leaves[size_t(~cur)];
            for (uint32_t i = leaf.first; i < leaf.first + leaf.count; ++i) {
                float t = 0.0f;
                if (tr.triangle(bvh.triangles[i], ray.tmax, t)) return true;
            }
        }
        if (stack.empty()) return false;
        cur = stack.back();
        stack.pop_back();
    }
}

AoImage render_cpu(const GpuBvh& bvh, const CameraRays& cam, const AoParams& p, int threads) {
    validate(p);
    AoImage out;
    out.width = p.width;
    out.height = p.height;
    out.pixels.assign(size_t(p.width) * size_t(p.height), p.background);
    std::vector<uint8_t> hit_mask(out.pixels.size(), 0);
    constexpr float kInf = std::numeric_limits<float>::infinity();

    std::atomic<int> next_row{0};
    const auto work = [&] {
        for (int y = next_row++; y < p.height; y = next_row++) {
            for (int x = 0; x < p.width; ++x) {
                const uint32_t pixel = uint32_t(y) * uint32_t(p.width) + uint32_t(x);
                const glm::vec3 dir = primary_direction(cam, x, y);
                const RayHit h = closest_hit(bvh, sbvh::Ray{cam.origin, dir, 0.0f, kInf});
                if (!h.hit) continue;
                const GpuTriangle& tri = bvh.triangles[h.slot];
                const glm::vec3 n = facing_normal(vec(tri.v0), vec(tri.v1), vec(tri.v2), dir);
                const glm::vec3 ao_org = offset_origin(cam.origin, dir, h.t, n, p.eps_floor);
                int open = 0;
                for (int s = 0; s < p.spp; ++s) {
                    uint32_t state = sample_state(pixel, uint32_t(s), p.seed);
                    const glm::vec3 d = cosine_direction(n, state);
                    if (!occluded(bvh, sbvh::Ray{ao_org, d, 0.0f, p.radius})) ++open;
                }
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
