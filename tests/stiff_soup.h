// Random stiff scenes for the builder tests: seeded soups that mix the stiff cases of
// scene/generators.h within one scene (scales from denormal to 1e37, offsets up to 1e37,
// degenerate, coplanar, duplicated, spanning and non-finite triangles), and builder
// parameters drawn from a seed. The generators give one stiff case a scene; bugs hide where
// they meet.
#pragma once

#include "core/build.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

namespace sbvh::stiff {

struct StiffSoup {
    TriangleSoup soup;
    std::string recipe;  // what the seed drew, for the failure message
};

inline StiffSoup random_stiff_soup(uint32_t seed) {
    std::mt19937 rng(seed);
    auto uniform = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
    auto chance = [&](double p) { return uniform(0, 1) < p; };
    StiffSoup out;
    const double scale = std::pow(10.0, uniform(-40, 37));  // below FLT_MIN (denormals) up to 1e37
    const double offset = chance(0.5) ? std::pow(10.0, uniform(0, 37)) * (chance(0.5) ? 1 : -1) : 0.0;
    const int n = 1 + int(uniform(0, 600));
    char recipe[160];
    std::snprintf(recipe, sizeof recipe, "seed %u: %d triangles, scale %.3g, offset %.3g", seed, n, scale, offset);
    out.recipe = recipe;
    auto point = [&]() {
        Vec3 p;
        for (int k = 0; k < 3; ++k) p[k] = float(offset + scale * uniform(-1, 1));
        return p;
    };
    const float plane = float(offset + scale * uniform(-1, 1));
    for (int i = 0; i < n; ++i) {
        Triangle t{{point(), point(), point()}};
        const double kind = uniform(0, 1);
        if (kind < 0.10 && !out.soup.empty()) {
            t = out.soup[size_t(uniform(0, double(out.soup.size())))];  // a duplicate
        } else if (kind < 0.18) {
            t.v[1] = t.v[0];  // an edge collapsed
        } else if (kind < 0.22) {
            t.v[1] = t.v[2] = t.v[0];  // a point
        } else if (kind < 0.30) {
            const double s = uniform(0, 1);  // collinear
            for (int k = 0; k < 3; ++k) t.v[2][k] = float(double(t.v[0][k]) + (double(t.v[1][k]) - t.v[0][k]) * s);
        } else if (kind < 0.45) {
            for (Vec3& v : t.v) v.z = plane;  // coplanar with others
        } else if (kind < 0.50) {
            for (int k = 0; k < 3; ++k) {  // spanning the scene
                t.v[0][k] = float(offset - scale);
                t.v[1][k] = float(offset + scale);
            }
        } else if (kind < 0.55) {
            const double tiny = scale * std::pow(10.0, uniform(-12, -3));  // a sliver
            for (int k = 0; k < 3; ++k) {
                t.v[1][k] = float(double(t.v[0][k]) + tiny * uniform(-1, 1));
                t.v[2][k] = float(double(t.v[0][k]) + tiny * uniform(-1, 1));
            }
        } else if (kind < 0.57) {
            const float bad[] = {NAN, INFINITY, -INFINITY};
            t.v[int(uniform(0, 3))][int(uniform(0, 3))] = bad[int(uniform(0, 3))];
        }
        out.soup.push_back(t);
    }
    return out;
}

inline size_t non_finite(const TriangleSoup& soup) {
    size_t bad = 0;
    for (const Triangle& t : soup) {
        bool finite = true;
        for (const Vec3& v : t.v)
            for (int k = 0; k < 3; ++k) finite = finite && std::isfinite(v[k]);
        bad += !finite;
    }
    return bad;
}

// Builder parameters drawn from the seed: bins, slack (none included), leaf sizes, alpha
// (spatial splits never, as Stich et al., or everywhere), depth limits and the cost ratio.
inline BuildParams random_params(uint32_t seed, std::string& drawn) {
    std::mt19937 rng(seed * 7919u);
    auto pick = [&](int n) { return size_t(std::uniform_int_distribution<int>(0, n - 1)(rng)); };
    BuildParams p;
    p.spatial_bins = 2 + int(pick(255));
    p.slack = std::array<double, 4>{0.0, 0.01, 0.5, 2.0}[pick(4)];
    p.max_leaf = std::array<uint32_t, 4>{1, 2, 8, 32}[pick(4)];
    p.min_leaf = std::min(p.max_leaf, std::array<uint32_t, 3>{1, 2, 4}[pick(3)]);
    p.alpha = std::array<double, 3>{0.0, 1e-5, 1.0}[pick(3)];
    p.max_depth = std::array<uint32_t, 3>{64, 8, 1}[pick(3)];
    p.traversal_cost = std::array<double, 3>{1.0, 0.01, 100.0}[pick(3)];
    char text[200];
    std::snprintf(text, sizeof text, "bins %d, slack %g, leaves %u..%u, alpha %g, max depth %u, Ct %g", p.spatial_bins,
                  p.slack, p.min_leaf, p.max_leaf, p.alpha, p.max_depth, p.traversal_cost);
    drawn = text;
    return p;
}

}  // namespace sbvh::stiff
