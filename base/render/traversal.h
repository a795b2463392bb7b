// The CPU reference's traversal and per-pixel work, templated on what watches its memory
// reads: the renderer passes NoFetchWatch (compiled away), the locality replay
// (locality/replay.h) a cache model. One traversal for both, so the replay walks the nodes
// and triangles the reference renderer reads, in the order it reads them.
//
// A watch has three members, each called before the corresponding read:
//   void node(uint32_t i);      // GpuBvh::nodes[i]
//   void leaf(uint32_t i);      // GpuBvh::leaves[i]
//   void triangle(uint32_t i);  // GpuBvh::triangles[i]
#pragma once

#include "core/intersect.h"
#include "render/ao_math.h"
#include "render/ao_types.h"
#include "render/gpu_bvh.h"

#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

namespace rt {

struct NoFetchWatch {
    void node(uint32_t) {}
    void leaf(uint32_t) {}
    void triangle(uint32_t) {}
};

struct RayHit {
    bool hit = false;
    float t = 0.0f;
    uint32_t triangle = 0;  // input triangle id (GpuTriangle::id)
    uint32_t slot = 0;      // index into GpuBvh::triangles
};

namespace detail {

// Same slack as the kernel's CULL_SCALE: nodes and triangles are tested against the best
// hit times this, so that ties are resolved by triangle id whatever the visiting order.
constexpr float kCullScale = 1.0f + 0x1p-18f;

inline glm::vec3 vec(const float v[3]) { return glm::vec3(v[0], v[1], v[2]); }

struct Traversal {
    glm::vec3 org, inv_dir;
    float tmin;
    sbvh::WatertightRay wray;

    explicit Traversal(const sbvh::Ray& ray)
        : org(ray.org), inv_dir(1.0f / ray.dir.x, 1.0f / ray.dir.y, 1.0f / ray.dir.z), tmin(ray.tmin), wray(ray) {}

    // Child `side` of node n.
    bool box(const GpuNode& n, int side, float tmax, float& t_entry) const {
        return sbvh::intersect_box(vec(n.lo + 3 * side), vec(n.hi + 3 * side), org, inv_dir, tmin, tmax, t_entry);
    }

    bool triangle(const GpuTriangle& tri, float tmax, float& t) const {
        float u, v;
        return sbvh::intersect_triangle(wray, vec(tri.v0), vec(tri.v1), vec(tri.v2), tmax, t, u, v);
    }
};

}  // namespace detail

// Closest hit in (ray.tmin, ray.tmax), ties to the smallest triangle id.
template <class Watch>
RayHit closest_hit_watched(const GpuBvh& bvh, const sbvh::Ray& ray, Watch& watch) {
    const detail::Traversal tr(ray);
    RayHit best;
    float best_t = ray.tmax;
    uint32_t best_id = std::numeric_limits<uint32_t>::max();
    thread_local std::vector<std::pair<int32_t, float>> stack;
    stack.clear();
    int32_t cur = 0;
    for (;;) {
        if (cur >= 0) {
            watch.node(uint32_t(cur));
            const GpuNode& n = bvh.nodes[size_t(cur)];
            const float limit = best_t * detail::kCullScale;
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
            watch.leaf(uint32_t(~cur));
            const GpuLeaf& leaf = bvh.leaves[size_t(~cur)];
            for (uint32_t i = leaf.first; i < leaf.first + leaf.count; ++i) {
                watch.triangle(i);
                const GpuTriangle& tri = bvh.triangles[i];
                float t = 0.0f;
                if (tr.triangle(tri, best_t * detail::kCullScale, t) && t < ray.tmax &&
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
            if (t_entry <= best_t * detail::kCullScale) {
                cur = node;
                found = true;
                break;
            }
        }
        if (!found) break;
    }
    return best;
}

// Any hit in (ray.tmin, ray.tmax).
template <class Watch>
bool occluded_watched(const GpuBvh& bvh, const sbvh::Ray& ray, Watch& watch) {
    const detail::Traversal tr(ray);
    thread_local std::vector<int32_t> stack;
    stack.clear();
    int32_t cur = 0;
    for (;;) {
        if (cur >= 0) {
            watch.node(uint32_t(cur));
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
            watch.leaf(uint32_t(~cur));
            const GpuLeaf& leaf = bvh.leaves[size_t(~cur)];
            for (uint32_t i = leaf.first; i < leaf.first + leaf.count; ++i) {
                watch.triangle(i);
                float t = 0.0f;
                if (tr.triangle(bvh.triangles[i], ray.tmax, t)) return true;
            }
        }
        if (stack.empty()) return false;
        cur = stack.back();
        stack.pop_back();
    }
}

// What pixel (x, y)'s primary ray gives its AO rays: whether it hit, and if so the common
// origin and the facing normal they are sampled about.
struct PrimaryHit {
    bool hit = false;
    glm::vec3 ao_origin{0.0f}, normal{0.0f};
};

template <class Watch>
PrimaryHit trace_primary(const GpuBvh& bvh, const CameraRays& cam, const AoParams& p, int x, int y, Watch& watch) {
    const glm::vec3 dir = primary_direction(cam, x, y);
    const RayHit h =
        closest_hit_watched(bvh, sbvh::Ray{cam.origin, dir, 0.0f, std::numeric_limits<float>::infinity()}, watch);
    PrimaryHit out;
    if (!h.hit) return out;
    const GpuTriangle& tri = bvh.triangles[h.slot];
    out.hit = true;
    out.normal = facing_normal(detail::vec(tri.v0), detail::vec(tri.v1), detail::vec(tri.v2), dir);
    out.ao_origin = offset_origin(cam.origin, dir, h.t, out.normal, p.eps_floor);
    return out;
}

// AO sample `s` of the pixel with linear index `pixel`: true when the ray escapes.
template <class Watch>
bool trace_ao_sample(const GpuBvh& bvh, const PrimaryHit& primary, const AoParams& p, uint32_t pixel, int s,
                     Watch& watch) {
    uint32_t state = sample_state(pixel, uint32_t(s), p.seed);
    const glm::vec3 d = cosine_direction(primary.normal, state);
    return !occluded_watched(bvh, sbvh::Ray{primary.ao_origin, d, 0.0f, p.radius}, watch);
}

}  // namespace rt
