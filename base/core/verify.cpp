#include "core/verify.h"

#include "core/intersect.h"
#include "util/hash.h"

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>
#include <utility>

namespace sbvh {
namespace {

constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
constexpr float kInf = std::numeric_limits<float>::infinity();
using ull = unsigned long long;

#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
std::string format(const char* fmt, ...) {
    char buf[512];
    va_list args;
    va_start(args, fmt);
    std::vsnprintf(buf, sizeof buf, fmt, args);
    va_end(args);
    return buf;
}

std::string str(const glm::dvec3& p) { return format("(%.9g, %.9g, %.9g)", p.x, p.y, p.z); }
std::string str(const Bounds& b) {
    return format("[(%.9g, %.9g, %.9g), (%.9g, %.9g, %.9g)]", double(b.lo.x), double(b.lo.y), double(b.lo.z),
                  double(b.hi.x), double(b.hi.y), double(b.hi.z));
}

bool has_nan(const Bounds& b) {
    return std::isnan(b.lo.x) || std::isnan(b.lo.y) || std::isnan(b.lo.z) || std::isnan(b.hi.x) ||
           std::isnan(b.hi.y) || std::isnan(b.hi.z);
}

// One random stream per (seed, stream) pair, so that a seed names the same check on every
// machine and each triangle's or ray's numbers do not depend on how many came before it.
struct Rng : util::SplitMix64 {
    Rng(uint64_t seed, uint64_t stream) : util::SplitMix64{seed ^ (stream * 0xd1b54a32d192ed03ull)} { next(); }
    uint64_t below(uint64_t n) { return std::min<uint64_t>(n - 1, uint64_t(uniform() * double(n))); }
};

glm::dvec3 dv(const Vec3& v) { return {v.x, v.y, v.z}; }

// Uniform point of the triangle (Osada et al.'s square-root parameterisation).
glm::dvec3 random_point(const Triangle& t, Rng& rng) {
    const double s = std::sqrt(rng.uniform()), r = rng.uniform();
    return (1.0 - s) * dv(t.v[0]) + s * (1.0 - r) * dv(t.v[1]) + s * r * dv(t.v[2]);
}

// Distance from p to the segment [a, b].
double segment_distance(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 ab = b - a;
    const double len2 = glm::dot(ab, ab);
    const double s = len2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + s * ab));
}

// Distance from p to the triangle abc, in double. A sliver (its height over the longest edge
// at most `thin`) is taken as its edges, whose distance exceeds the triangle's by at most
// that height: its face's normal is too ill-conditioned to say which side p is on.
double triangle_distance(const glm::dvec3& p, const Triangle& t, double thin) {
    const glm::dvec3 a = dv(t.v[0]), b = dv(t.v[1]), c = dv(t.v[2]);
    const glm::dvec3 n = glm::cross(b - a, c - a);
    const double area2 = glm::length(n);
    const double longest = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
    if (area2 > thin * longest && glm::dot(glm::cross(b - a, p - a), n) >= 0.0 &&
        glm::dot(glm::cross(c - b, p - b), n) >= 0.0 && glm::dot(glm::cross(a - c, p - c), n) >= 0.0)
        return std::fabs(glm::dot(p - a, n)) / area2;  // over the face
    return std::min({segment_distance(p, a, b), segment_distance(p, b, c), segment_distance(p, c, a)});
}

class Verifier {
public:
    Verifier(const TriangleSoup& triangles, const Tree& tree, const VerifyOptions& options)
        : tris_(triangles), tree_(tree), opt_(options) {}

    VerifyReport run() {
        rep_.triangles = tris_.size();
        finite_.resize(tris_.size());
        for (size_t i = 0; i < tris_.size(); ++i) {
            finite_[i] = tris_[i].is_finite();
            if (!finite_[i]) ++rep_.skipped_triangles;
        }
        if (tree_.nodes.empty()) {
            // The builder's answer to an input without a finite triangle.
            if (rep_.skipped_triangles != tris_.size())
                fail([&] { return format("tree: no nodes, but %llu finite triangles", ull(tris_.size() - rep_.skipped_triangles)); });
            if (!tree_.references.empty())
                fail([&] { return format("tree: no nodes, but %llu references", ull(tree_.references.size())); });
        } else {
            const bool sound = check_structure();
            check_references(sound);
            check_coverage();
            if (sound) {
                check_sah();
                check_rays();
            }
        }
        rep_.ok = rep_.error_count == 0;
        return std::move(rep_);
    }

private:
    // Messages are built only while there is room for them: a broken tree of a million
    // nodes must not cost a million formatted strings.
    template <typename Message>
    void fail(Message&& message) {
        ++rep_.error_count;
        if (rep_.errors.size() < VerifyReport::kMaxErrors) rep_.errors.push_back(message());
    }

    const Node& node(uint32_t i) const { return tree_.nodes[i]; }

    // (a) and (b). Returns whether the structure is a proper tree (NaN and containment
    // errors do not make it unsound: traversal still terminates).
    bool check_structure() {
        const size_t n = tree_.nodes.size();
        const uint64_t refs = tree_.references.size();
        bool sound = true;
        std::vector<uint32_t> parent(n, kNone);
        std::vector<uint8_t> reached(n, 0);
        std::vector<std::pair<uint32_t, uint32_t>> stack{{0u, 1u}};
        reached[0] = 1;
        while (!stack.empty()) {
            const uint32_t i = stack.back().first, depth = stack.back().second;
            stack.pop_back();
            ++rep_.nodes;
            rep_.depth = std::max<uint64_t>(rep_.depth, depth);
            const Node& nd = node(i);
            if (has_nan(nd.box)) fail([&] { return format("node %u: NaN in its box %s", i, str(nd.box).c_str()); });
            if (nd.is_leaf()) {
                ++rep_.leaves;
                if (uint64_t(nd.a) + nd.count > refs) {
                    sound = false;
                    fail([&] {
                        return format("node %u: leaf references [%u, %llu) run past the %llu references", i, nd.a,
                                      ull(uint64_t(nd.a) + nd.count), ull(refs));
                    });
                } else {
                    leaves_.push_back(i);
                }
                continue;
            }
            if (nd.a == nd.b) {
                sound = false;
                fail([&] { return format("node %u: both children are node %u", i, nd.a); });
            }
            const uint32_t children[2] = {nd.a, nd.b};
            for (int k = nd.a == nd.b ? 1 : 0; k < 2; ++k) {
                const uint32_t c = children[k];
                if (c >= n) {
                    sound = false;
                    fail([&] { return format("node %u: child %u out of range (%llu nodes)", i, c, ull(n)); });
                    continue;
                }
                if (reached[c]) {
                    sound = false;
                    fail([&] {
                        return parent[c] == kNone
                                   ? format("node %u: child %u is the root (a cycle)", i, c)
                                   : format("node %u: child %u was already reached from node %u (a cycle or a shared subtree)",
                                            i, c, parent[c]);
                    });
                    continue;
                }
                reached[c] = 1;
                parent[c] = i;
                if (!nd.box.contains(node(c).box))
                    fail([&] {
                        return format("node %u: box %s is not inside its parent node %u's box %s", c,
                                      str(node(c).box).c_str(), i, str(nd.box).c_str());
                    });
                stack.push_back({c, depth + 1});
            }
        }
        for (size_t i = 0; i < n; ++i)
            if (!reached[i]) {
                sound = false;
                fail([&] { return format("node %llu: not reachable from the root", ull(i)); });
            }
        std::sort(leaves_.begin(), leaves_.end());
        return sound;
    }

    // (c) and (e), and the triangle -> leaves index that (d) and the messages use.
    void check_references(bool sound) {
        const uint64_t refs = tree_.references.size();
        const size_t n_tri = tris_.size();
        std::vector<uint32_t> slot_owner(refs, kNone);
        std::vector<uint32_t> last_leaf(n_tri, kNone);
        tri_first_.assign(n_tri + 1, 0);
        uint64_t held = 0;
        for (uint32_t leaf : leaves_) {
            const Node& nd = node(leaf);
            held += nd.count;
            for (uint64_t s = nd.a; s < uint64_t(nd.a) + nd.count; ++s) {
                if (slot_owner[s] != kNone) {
                    fail([&] { return format("node %u: reference slot %llu also belongs to node %u", leaf, ull(s), slot_owner[s]); });
                    continue;
                }
                slot_owner[s] = leaf;
                const uint32_t id = tree_.references[s];
                if (id >= n_tri) {
                    fail([&] {
                        return format("node %u: reference slot %llu holds triangle id %u, but there are %llu triangles",
                                      leaf, ull(s), id, ull(n_tri));
                    });
                } else if (last_leaf[id] == leaf) {
                    fail([&] { return format("node %u: references triangle %u twice", leaf, id); });
                } else {
                    last_leaf[id] = leaf;
                    ++tri_first_[id + 1];
                }
            }
        }
        rep_.references = held;
        if (held != refs)
            fail([&] { return format("tree: leaves hold %llu references, the reference array has %llu", ull(held), ull(refs)); });
        if (sound && rep_.nodes != 2 * rep_.leaves - 1)
            fail([&] { return format("tree: %llu nodes for %llu leaves, expected %llu", ull(rep_.nodes), ull(rep_.leaves), ull(2 * rep_.leaves - 1)); });
        for (size_t i = 0; i < n_tri; ++i)
            if (finite_[i] && tri_first_[i + 1] == 0)
                fail([&] { return format("triangle %llu: referenced by no leaf", ull(i)); });

        // Triangle -> leaves, as compressed rows; leaves_ is sorted, so rows are too.
        for (size_t i = 0; i < n_tri; ++i) tri_first_[i + 1] += tri_first_[i];
        tri_leaves_.resize(tri_first_[n_tri]);
        std::vector<uint64_t> fill(tri_first_.begin(), tri_first_.end() - 1);
        std::fill(last_leaf.begin(), last_leaf.end(), kNone);
        for (uint32_t leaf : leaves_) {
            const Node& nd = node(leaf);
            for (uint64_t s = nd.a; s < uint64_t(nd.a) + nd.count; ++s) {
                if (slot_owner[s] != leaf) continue;
                const uint32_t id = tree_.references[s];
                if (id >= n_tri || last_leaf[id] == leaf) continue;
                last_leaf[id] = leaf;
                tri_leaves_[fill[id]++] = leaf;
            }
        }
    }

    std::string leaves_of(uint32_t tri) const {
        std::string s;
        const uint64_t first = tri_first_[tri], last = tri_first_[tri + 1];
        for (uint64_t k = first; k < last && k < first + 6; ++k) s += (k > first ? ", " : "") + std::to_string(tri_leaves_[k]);
        if (last - first > 6) s += format(" and %llu more", ull(last - first - 6));
        return last == first ? "no node" : (last - first == 1 ? "node " : "nodes ") + s;
    }

    // (d): every sampled point of a triangle lies in one of the boxes of its leaves. A point
    // is computed in double and clamped to the triangle's own bounds: the exact point lies
    // inside them, and without the clamp a flat triangle on a box face could round outside.
    void check_coverage() {
        const int samples = std::max(0, opt_.samples_per_triangle);
        for (uint32_t i = 0; i < tris_.size(); ++i) {
            const uint64_t first = tri_first_[i], last = tri_first_[i + 1];
            if (!finite_[i] || first == last) continue;
            const Triangle& t = tris_[i];
            const Bounds tb = t.bounds();
            const glm::dvec3 lo = dv(tb.lo), hi = dv(tb.hi);
            auto covered = [&](glm::dvec3 p) {
                p = glm::dvec3(std::clamp(p.x, lo.x, hi.x), std::clamp(p.y, lo.y, hi.y), std::clamp(p.z, lo.z, hi.z));
                for (uint64_t k = first; k < last; ++k) {
                    const Bounds& b = node(tri_leaves_[k]).box;
                    if (p.x >= double(b.lo.x) && p.y >= double(b.lo.y) && p.z >= double(b.lo.z) &&
                        p.x <= double(b.hi.x) && p.y <= double(b.hi.y) && p.z <= double(b.hi.z))
                        return true;
                }
                return false;
            };
            // what and k name the point: "vertex 1", "centroid" (k < 0), "random point 3".
            auto check = [&](const glm::dvec3& p, const char* what, int k) {
                ++rep_.points_checked;
                if (covered(p)) return true;
                fail([&] {
                    const std::string name = k < 0 ? std::string(what) : format("%s %d", what, k);
                    return format("triangle %u: %s %s lies outside the box of every leaf that references it (%s)", i,
                                  name.c_str(), str(p).c_str(), leaves_of(i).c_str());
                });
                return false;  // one error per triangle is enough
            };
            const glm::dvec3 a = dv(t.v[0]), b = dv(t.v[1]), c = dv(t.v[2]);
            if (!check(a, "vertex", 0) || !check(b, "vertex", 1) || !check(c, "vertex", 2) ||
                !check(0.5 * (a + b), "midpoint of edge 01", -1) || !check(0.5 * (b + c), "midpoint of edge 12", -1) ||
                !check(0.5 * (c + a), "midpoint of edge 20", -1) || !check((a + b + c) / 3.0, "centroid", -1))
                continue;
            Rng rng(opt_.seed, i);
            for (int k = 0; k < samples; ++k)
                if (!check(random_point(t, rng), "random point", k + 1)) break;
        }
    }

    // (f): the SAH by a plain loop over the node array, not sbvh's traversal.
    void check_sah() {
        const double root_area = node(0).box.area();
        double inner = 0.0, leaves = 0.0;
        for (const Node& nd : tree_.nodes) {
            if (nd.is_leaf())
                leaves += double(nd.count) * nd.box.area();
            else
                inner += nd.box.area();
        }
        rep_.sah = root_area == 0.0 ? 0.0 : (opt_.traversal_cost * inner + opt_.intersection_cost * leaves) / root_area;
        rep_.tree_sah = sah_cost(tree_, opt_.traversal_cost, opt_.intersection_cost);
        const double a = rep_.sah, b = rep_.tree_sah;
        const bool agree = (std::isnan(a) && std::isnan(b)) || a == b ||
                           std::fabs(a - b) <= 1e-9 * std::max(std::fabs(a), std::fabs(b));
        if (!agree)
            fail([&] { return format("SAH: sbvh::sah_cost gives %.17g, the verifier's own sum %.17g", b, a); });
    }

    // (g): closest hits through the tree against a loop over every triangle.
    //
    // The float triangle test overflows or underflows for coordinates far from 1 (its
    // products grow with the cube of the coordinates: no hits at all around 1e13 or 1e-13),
    // so such scenes are checked scaled by a power of two that brings them near 1. Scaling
    // by 2^e is exact for normal floats and monotone for the rest, so every box still
    // contains what it contained before.
    void check_rays() {
        std::vector<uint32_t> ids;
        for (uint32_t i = 0; i < tris_.size(); ++i)
            if (finite_[i]) ids.push_back(i);
        if (ids.empty() || opt_.rays <= 0) return;
        const uint64_t cap = std::max<uint64_t>(1, uint64_t(VerifyReport::kMaxBruteForceTests / double(ids.size())));
        const uint64_t rays = std::min<uint64_t>(uint64_t(opt_.rays), cap);

        double max_abs = 0.0;
        for (uint32_t i : ids)
            for (const Vec3& v : tris_[i].v)
                max_abs = std::max({max_abs, std::fabs(double(v.x)), std::fabs(double(v.y)), std::fabs(double(v.z))});
        scale_exp_ = range_scale_exponent(max_abs);
        auto scaled = [&](const Vec3& v) {
            return Vec3(std::ldexp(v.x, scale_exp_), std::ldexp(v.y, scale_exp_), std::ldexp(v.z, scale_exp_));
        };
        ray_tris_ = &tris_;
        if (scale_exp_ != 0) {
            scaled_tris_ = tris_;
            for (uint32_t i : ids)
                for (Vec3& v : scaled_tris_[i].v) v = scaled(v);
            ray_tris_ = &scaled_tris_;
        }
        boxes_.resize(tree_.nodes.size());
        for (size_t i = 0; i < boxes_.size(); ++i) {
            boxes_[i].lo = scaled(node(uint32_t(i)).box.lo);
            boxes_[i].hi = scaled(node(uint32_t(i)).box.hi);
        }
        const TriangleSoup& tris = *ray_tris_;

        glm::dvec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
        for (uint32_t i : ids)
            for (const Vec3& v : tris[i].v) {
                lo = glm::min(lo, dv(v));
                hi = glm::max(hi, dv(v));
            }
        // Origins come from the scene box grown by a quarter of its largest extent on every
        // axis, so a flat scene still gets origins off its plane.
        double extent = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
        if (extent == 0.0) extent = std::max(1e-30, 1e-3 * std::max({std::fabs(lo.x), std::fabs(lo.y), std::fabs(lo.z)}));
        const glm::dvec3 olo = lo - 0.25 * extent, ohi = hi + 0.25 * extent;
        constexpr double kMax = std::numeric_limits<float>::max();
        auto to_float = [&](const glm::dvec3& p) {
            return glm::vec3(float(std::clamp(p.x, -kMax, kMax)), float(std::clamp(p.y, -kMax, kMax)),
                             float(std::clamp(p.z, -kMax, kMax)));
        };

        for (uint64_t k = 0; k < rays; ++k) {
            Rng rng(opt_.seed ^ 0x5eed5eed5eed5eedull, k);
            auto origin = [&] {
                return glm::dvec3(olo.x + rng.uniform() * (ohi.x - olo.x), olo.y + rng.uniform() * (ohi.y - olo.y),
                                  olo.z + rng.uniform() * (ohi.z - olo.z));
            };
            auto direction = [&] {
                const double z = 2.0 * rng.uniform() - 1.0, phi = 6.283185307179586 * rng.uniform();
                const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
                return glm::dvec3(r * std::cos(phi), r * std::sin(phi), z);
            };
            const Triangle& target = tris[ids[rng.below(ids.size())]];
            glm::dvec3 org, dir;
            switch (k % 4) {
            case 0:  // anywhere, any way
                org = origin();
                dir = direction();
                break;
            case 1:  // at a random interior point
                org = origin();
                dir = random_point(target, rng) - org;
                break;
            case 2: {  // at an interior point along an axis: zero direction components
                const glm::dvec3 p = random_point(target, rng);
                dir = glm::dvec3(0.0);
                dir[int(rng.below(3))] = rng.uniform() < 0.5 ? -1.0 : 1.0;
                org = p - dir * (extent * (0.25 + rng.uniform()));
                break;
            }
            default: {  // at a vertex or an edge midpoint, where watertightness matters
                const int corner = int(rng.below(6));
                const glm::dvec3 v0 = dv(target.v[corner % 3]), v1 = dv(target.v[(corner + 1) % 3]);
                org = origin();
                dir = (corner < 3 ? v0 : 0.5 * (v0 + v1)) - org;
                break;
            }
            }
            const double len = std::sqrt(dir.x * dir.x + dir.y * dir.y + dir.z * dir.z);
            dir = len > 0.0 && std::isfinite(len) ? dir / len : direction();
            check_ray(k, Ray{to_float(org), to_float(dir), 0.0f, kInf}, lo, hi, ids);
        }
        rep_.rays_checked = rays;
    }

    // Closest hit through the tree. Boxes are culled only when they start clearly behind
    // the nearest hit so far: the triangle test's t may be off by a few ulps of the
    // vertices' distance from the origin, and for a triangle clipped by a spatial split
    // those vertices may lie far outside its leaf's box, beyond intersect_box's own growth;
    // exact culling could then drop the closer of two near-tied hits, which says nothing
    // about the tree. The margin is 1e-5 of the scene's reach from the origin, in t along
    // the dominant axis: far above that error, far below a change in what a ray visits.
    //
    // `slack` is that margin as a distance. A hit counts only where it lies on its triangle
    // (on_its_triangle), here and in brute force alike.
    float traverse(const Ray& ray, const WatertightRay& wr, double slack, uint32_t& hit_id) {
        const double dmax = std::max({std::fabs(ray.dir.x), std::fabs(ray.dir.y), std::fabs(ray.dir.z)});
        const float margin = float(slack / dmax);
        const TriangleSoup& tris = *ray_tris_;
        const glm::vec3 inv_dir(1.0f / ray.dir.x, 1.0f / ray.dir.y, 1.0f / ray.dir.z);
        float best = ray.tmax, t, u, v;
        hit_id = kNone;
        stack_.clear();
        float entry;
        if (intersect_box(boxes_[0].lo, boxes_[0].hi, ray.org, inv_dir, ray.tmin, ray.tmax, entry))
            stack_.push_back({0u, entry});
        while (!stack_.empty()) {
            const auto [i, te] = stack_.back();
            stack_.pop_back();
            if (te > best + margin) continue;
            const Node& nd = node(i);
            if (nd.is_leaf()) {
                for (uint64_t s = nd.a; s < uint64_t(nd.a) + nd.count; ++s) {
                    const uint32_t id = tree_.references[s];
                    if (id >= tris.size() || !finite_[id]) continue;
                    if (intersect_triangle(wr, tris[id].v[0], tris[id].v[1], tris[id].v[2], best, t, u, v) &&
                        on_its_triangle(ray, tris[id], t)) {
                        best = t;
                        hit_id = id;
                    }
                }
                continue;
            }
            float ta = 0.0f, tb = 0.0f;
            const bool hit_a = intersect_box(boxes_[nd.a].lo, boxes_[nd.a].hi, ray.org, inv_dir, ray.tmin,
                                                 ray.tmax, ta) && ta <= best + margin;
            const bool hit_b = intersect_box(boxes_[nd.b].lo, boxes_[nd.b].hi, ray.org, inv_dir, ray.tmin,
                                                 ray.tmax, tb) && tb <= best + margin;
            // Nearer child on top, so it is searched first and tightens best.
            if (hit_a && hit_b && ta <= tb) {
                stack_.push_back({nd.b, tb});
                stack_.push_back({nd.a, ta});
            } else {
                if (hit_a) stack_.push_back({nd.a, ta});
                if (hit_b) stack_.push_back({nd.b, tb});
            }
        }
        return best;
    }

    // Whether the hit that intersect_triangle reports at t lies on the triangle at all: the
    // point p = org + t dir within half of intersect_box's growth (kBoxGrowth of p's reach
    // from the origin) of it, in double. A box that holds the triangle's exact point nearest
    // p then still holds p once grown, so the traversal cannot miss a hit that counts.
    // Needle-thin and nearly edge-on triangles are outside the triangle test's guarantee
    // (core/intersect.h): its t can then be off by far more than a rounding, at a point that
    // no box of the tree need hold. In random stiff scenes (tests/test_stiff_random.cpp) two
    // slivers were "hit" 2.0e-14 off at a scale of 7e-14 and 1.6e29 off at 6e29, where the ray
    // misses them in double; the fuzzer (fuzz/fuzz_builder.cpp) found a needle 2.3e38 long
    // "hit" 9e33 off (fuzz/regressions/builder/needle-hit-off-its-box). Such a hit says
    // nothing of the tree.
    static bool on_its_triangle(const Ray& ray, const Triangle& tri, float t) {
        const glm::dvec3 o = dv(ray.org), p = o + double(t) * dv(ray.dir);
        const double reach = std::max({std::fabs(p.x - o.x), std::fabs(p.y - o.y), std::fabs(p.z - o.z)});
        const double within = 0.5 * double(kBoxGrowth) * reach;
        return triangle_distance(p, tri, within) <= within;
    }

    void check_ray(uint64_t k, const Ray& ray, const glm::dvec3& lo, const glm::dvec3& hi,
                   const std::vector<uint32_t>& ids) {
        const WatertightRay wr(ray);
        const TriangleSoup& tris = *ray_tris_;
        float t, u, v;

        const glm::dvec3 o = dv(ray.org);
        const double reach = std::max({std::fabs(lo.x - o.x), std::fabs(hi.x - o.x), std::fabs(lo.y - o.y),
                                       std::fabs(hi.y - o.y), std::fabs(lo.z - o.z), std::fabs(hi.z - o.z)});
        const double slack = 1e-5 * reach;  // the traversal's margin (above), as a distance

        float brute_t = ray.tmax;
        uint32_t brute_id = kNone;
        for (uint32_t i : ids) {
            if (!intersect_triangle(wr, tris[i].v[0], tris[i].v[1], tris[i].v[2], brute_t, t, u, v)) continue;
            if (!on_its_triangle(ray, tris[i], t)) {
                ++rep_.hits_off_triangle;
                continue;
            }
            brute_t = t;
            brute_id = i;
        }

        uint32_t tree_id;
        const float tree_t = traverse(ray, wr, slack, tree_id);

        if (brute_id != kNone) ++rep_.rays_hit;
        uint32_t bits_tree, bits_brute;
        std::memcpy(&bits_tree, &tree_t, 4);
        std::memcpy(&bits_brute, &brute_t, 4);
        // Triangles sharing the hit t (an edge, a vertex, coplanar overlap) may win in either
        // order; only t has to agree.
        if ((brute_id == kNone) == (tree_id == kNone) && bits_tree == bits_brute) return;
        fail([&] {
            // Reported in the scene's own units.
            const double unscale = std::ldexp(1.0, -scale_exp_);
            std::string m = "ray " + std::to_string(k) + " from " + str(unscale * dv(ray.org)) + " along " +
                            str(dv(ray.dir)) + ": the tree ";
            m += tree_id == kNone ? std::string("finds nothing")
                                  : format("finds triangle %u at t = %.9g", tree_id, unscale * double(tree_t));
            if (brute_id == kNone) return m + ", brute force finds nothing";
            return m + format(", brute force finds triangle %u at t = %.9g", brute_id, unscale * double(brute_t)) +
                   " (in " + leaves_of(brute_id) + ")";
        });
    }

    const TriangleSoup& tris_;
    const Tree& tree_;
    const VerifyOptions& opt_;
    VerifyReport rep_;
    std::vector<uint8_t> finite_;
    std::vector<uint32_t> leaves_;        // reached leaves with valid ranges, ascending
    std::vector<uint64_t> tri_first_;     // triangle i's leaves: tri_leaves_[tri_first_[i], tri_first_[i + 1])
    std::vector<uint32_t> tri_leaves_;
    // For (g): the triangles and node boxes scaled by 2^scale_exp_ (the triangles only
    // when scale_exp_ != 0; ray_tris_ points at whichever is in use).
    int scale_exp_ = 0;
    TriangleSoup scaled_tris_;
    const TriangleSoup* ray_tris_ = nullptr;
    std::vector<Bounds> boxes_;
    std::vector<std::pair<uint32_t, float>> stack_;
};

}  // namespace

VerifyReport verify_tree(const TriangleSoup& triangles, const Tree& tree, const VerifyOptions& options) {
    return Verifier(triangles, tree, options).run();
}

std::string format_summary(const VerifyReport& r) {
    const std::string counts = format("%llu nodes, %llu leaves, SAH %.6g, %llu rays, %llu points", ull(r.nodes),
                                      ull(r.leaves), r.sah, ull(r.rays_checked), ull(r.points_checked));
    if (r.ok) return "OK: " + counts;
    std::string s = format("FAILED: %llu error%s (%s)", ull(r.error_count), r.error_count == 1 ? "" : "s", counts.c_str());
    for (const std::string& e : r.errors) s += "\n  " + e;
    if (r.error_count > r.errors.size()) s += format("\n  ... and %llu more", ull(r.error_count - r.errors.size()));
    return s;
}

}  // namespace sbvh
