// Axis-aligned bounding box and the one robust surface-area routine every cost uses.
#pragma once

#include <glm/vec3.hpp>
#include <glm/common.hpp>

#include <cmath>
#include <limits>

namespace sbvh {

using Vec3 = glm::vec3;

struct Bounds {
    Vec3 lo{std::numeric_limits<float>::infinity()};
    Vec3 hi{-std::numeric_limits<float>::infinity()};

    static Bounds empty() { return {}; }
    bool is_empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }

    void grow(const Vec3& p) { lo = glm::min(lo, p); hi = glm::max(hi, p); }
    void grow(const Bounds& b) { lo = glm::min(lo, b.lo); hi = glm::max(hi, b.hi); }

    // Surface area in double: extents up to 2 * FLT_MAX and their products stay finite,
    // and areas of boxes around 1e-30 do not underflow to zero. An empty box has area 0.
    double area() const {
        const double dx = double(hi.x) - double(lo.x);
        const double dy = double(hi.y) - double(lo.y);
        const double dz = double(hi.z) - double(lo.z);
        // is_empty(), from the extents: a difference of two floats rounds to a double of its sign.
        if ((dx < 0.0) | (dy < 0.0) | (dz < 0.0)) return 0.0;
        return 2.0 * (dx * dy + dy * dz + dz * dx);
    }

    bool contains(const Bounds& b) const {
        return b.is_empty() || (lo.x <= b.lo.x && lo.y <= b.lo.y && lo.z <= b.lo.z &&
                                hi.x >= b.hi.x && hi.y >= b.hi.y && hi.z >= b.hi.z);
    }
};

inline Bounds join(const Bounds& a, const Bounds& b) {
    Bounds r = a;
    r.grow(b);
    return r;
}

inline Bounds intersect(const Bounds& a, const Bounds& b) {
    Bounds r;
    r.lo = glm::max(a.lo, b.lo);
    r.hi = glm::min(a.hi, b.hi);
    return r;  // may be empty (lo > hi on some axis)
}

}  // namespace sbvh
