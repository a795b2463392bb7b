// The CPU's one traversal of the GPU tree and the per-pixel work built on it. traverse() is
// templated on the query (the closest hit, or any hit) and on a watch that sees every memory
// read: the reference renderer passes NoFetchWatch (compiled away), the locality replay
// (locality/replay.h) a cache model, so the replay walks the nodes and triangles the
// reference renderer reads, in the order it reads them.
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

// Closest: the hit in (ray.tmin, ray.tmax) with the smallest t, ties to the smallest
// triangle id, so that the answer does not depend on the visiting order. Any: the first hit
// in (ray.tmin, ray.tmax) found, which ends the walk; only whether there is one is defined.
enum class Query { Closest, Any };

namespace detail {

constexpr float kCullScale = AO_CULL_SCALE;

inline glm::vec3 vec(const float v[3]) { return glm::vec3(v[0], v[1], v[2]); }

struct RayTests {
    glm::vec3 org, inv_dir;
    float tmin;
    sbvh::WatertightRay wray;

    explicit RayTests(const sbvh::Ray& ray)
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

// Depth first, the nearer child (by box entry) first; a closest-hit walk skips a popped
// subtree that starts past the best hit.
template <Query Q, class Watch>
RayHit traverse(const GpuBvh& bvh, const sbvh::Ray& ray, Watch& watch) {
    const detail::RayTests tests(ray);
    RayHit best;
    float best_t = ray.tmax;
    uint32_t best_id = std::numeric_limits<uint32_t>::max();
    // How far a box or triangle may start and still matter.
    const auto limit = [&] { return Q == Query::Closest ? best_t * detail::kCullScale : ray.tmax; };
    thread_local std::vector<std::pair<int32_t, float>> stack;  // (node, its box entry)
    stack.clear();
    int32_t cur = 0;
    for (;;) {
        if (cur >= 0) {
            watch.node(uint32_t(cur));
            const GpuNode& n = bvh.nodes[size_t(cur)];
            float t0 = 0.0f, t1 = 0.0f;
            const bool h0 = tests.box(n, 0, limit(), t0);
            const bool h1 = tests.box(n, 1, limit(), t1);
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
                if (!tests.triangle(tri, limit(), t)) continue;
                if constexpr (Q == Query::Closest)
                    if (!(t < ray.tmax && (t < best_t || (t == best_t && tri.id < best_id)))) continue;
                best_t = t;
                best_id = tri.id;
                best = RayHit{true, t, tri.id, i};
                if constexpr (Q == Query::Any) return best;
            }
        }
        bool found = false;
        while (!stack.empty()) {
            const auto [node, t_entry] = stack.back();
            stack.pop_back();
            if (Q == Query::Any || t_entry <= limit()) {
                cur = node;
                found = true;
                break;
            }
        }
        if (!found) break;
    }
    return best;
}

// What pixel (x, y)'s primary ray gives its AO rays: whether it hit, and if so the common
// origin and the facing normal they are sampled about.
struct PrimaryHit {
    bool hit = false;
    glm::vec3 ao_origin{0.0f}, normal{0.0f};
};

// Pixel (x, y)'s primary ray, (0, inf) from the camera.
inline sbvh::Ray primary_ray(const CameraRays& cam, int x, int y) {
    return sbvh::Ray{cam.origin, primary_direction(cam, x, y), 0.0f, std::numeric_limits<float>::infinity()};
}

// AO sample `s` of the pixel with linear index `pixel`, (0, radius) from the primary hit.
inline sbvh::Ray ao_ray(const PrimaryHit& primary, const AoParams& p, uint32_t pixel, int s) {
    uint32_t state = sample_state(pixel, uint32_t(s), p.seed);
    return sbvh::Ray{primary.ao_origin, cosine_direction(primary.normal, &state), 0.0f, p.radius};
}

template <class Watch>
PrimaryHit trace_primary(const GpuBvh& bvh, const CameraRays& cam, const AoParams& p, int x, int y, Watch& watch) {
    const sbvh::Ray ray = primary_ray(cam, x, y);
    const RayHit h = traverse<Query::Closest>(bvh, ray, watch);
    PrimaryHit out;
    if (!h.hit) return out;
    const GpuTriangle& tri = bvh.triangles[h.slot];
    out.hit = true;
    out.normal = facing_normal(detail::vec(tri.v0), detail::vec(tri.v1), detail::vec(tri.v2), ray.dir);
    out.ao_origin = offset_origin(cam.origin, ray.dir, h.t, out.normal, p.eps_floor);
    return out;
}

// True when AO sample `s` of the pixel with linear index `pixel` escapes.
template <class Watch>
bool trace_ao_sample(const GpuBvh& bvh, const PrimaryHit& primary, const AoParams& p, uint32_t pixel, int s,
                     Watch& watch) {
    return !traverse<Query::Any>(bvh, ao_ray(primary, p, pixel, s), watch).hit;
}

}  // namespace rt
