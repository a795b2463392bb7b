// A triangle in world space, the builder's only input primitive.
#pragma once

#include "core/bounds.h"

#include <vector>

namespace sbvh {

struct Triangle {
    Vec3 v[3];

    Bounds bounds() const {
        Bounds b;
        b.grow(v[0]);
        b.grow(v[1]);
        b.grow(v[2]);
        return b;
    }
    bool is_finite() const {
        for (const Vec3& p : v)
            if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) return false;
        return true;
    }
};

using TriangleSoup = std::vector<Triangle>;

}  // namespace sbvh
