// Procedural scene generators.
//
// Determinism: std::mt19937_64's output sequence is fixed by the standard, but the
// <random> distributions and libm's sin/cos are not, so this file maps raw 64-bit outputs
// to numbers itself and builds sines from +, -, *, / only. RNG draws are made in separate
// statements because the order in which function arguments are evaluated is unspecified.
#include "scene/generators.h"

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

namespace scene {
namespace {

using glm::dvec3;
using sbvh::Triangle;
using sbvh::TriangleSoup;

constexpr double kPi = 3.141592653589793;

class Rng {
public:
    explicit Rng(uint64_t seed) : engine_(seed) {}
    // 53 random bits: every double in [0, 1) on the 2^-53 grid is equally likely.
    double uniform() { return double(engine_() >> 11) * 0x1.0p-53; }
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
    // Uniform in [0, n), n > 0, by rejection so that no value is favoured.
    uint64_t below(uint64_t n) {
        const uint64_t limit = UINT64_MAX - UINT64_MAX % n;
        for (;;) {
            const uint64_t x = engine_();
            if (x < limit) return x % n;
        }
    }
    int64_t integer(int64_t lo, int64_t hi) { return lo + int64_t(below(uint64_t(hi - lo + 1))); }
    dvec3 in_cube(double lo, double hi) {
        const double x = uniform(lo, hi);
        const double y = uniform(lo, hi);
        const double z = uniform(lo, hi);
        return {x, y, z};
    }
    dvec3 in_ball(double r) {
        for (;;) {
            const dvec3 p = in_cube(-1.0, 1.0);
            if (glm::dot(p, p) <= 1.0) return p * r;
        }
    }
    dvec3 direction() {
        for (;;) {
            const dvec3 p = in_cube(-1.0, 1.0);
            const double l2 = glm::dot(p, p);
            if (l2 <= 1.0 && l2 > 1e-6) return p / std::sqrt(l2);
        }
    }

private:
    std::mt19937_64 engine_;
};

// sin and cos of x by reduction to [-pi/4, pi/4] and Taylor polynomials (error ~1e-16).
void sin_cos(double x, double& s, double& c) {
    const double half_pi = kPi / 2;
    const double q = std::floor(x / half_pi + 0.5);
    const double r = x - q * half_pi;  // q * half_pi is inexact for huge x; angles here are small
    const double r2 = r * r;
    const double sr =
        r * (1 + r2 * (-1.0 / 6 + r2 * (1.0 / 120 + r2 * (-1.0 / 5040 + r2 * (1.0 / 362880 +
             r2 * (-1.0 / 39916800 + r2 * (1.0 / 6227020800.0 + r2 * (-1.0 / 1307674368000.0))))))));
    const double cr =
        1 + r2 * (-1.0 / 2 + r2 * (1.0 / 24 + r2 * (-1.0 / 720 + r2 * (1.0 / 40320 +
            r2 * (-1.0 / 3628800 + r2 * (1.0 / 479001600 + r2 * (-1.0 / 87178291200.0)))))));
    const int64_t quadrant = (int64_t(q) % 4 + 4) % 4;
    switch (quadrant) {
        case 0: s = sr, c = cr; break;
        case 1: s = cr, c = -sr; break;
        case 2: s = -sr, c = -cr; break;
        default: s = -cr, c = sr; break;
    }
}

double det_sin(double x) {
    double s, c;
    sin_cos(x, s, c);
    return s;
}

sbvh::Vec3 to_float(const dvec3& p) { return {float(p.x), float(p.y), float(p.z)}; }

// Triangle soup under construction; geometry is computed in double, stored as float.
struct Mesh {
    TriangleSoup out;

    void tri(const dvec3& a, const dvec3& b, const dvec3& c) {
        Triangle t;
        t.v[0] = to_float(a);
        t.v[1] = to_float(b);
        t.v[2] = to_float(c);
        out.push_back(t);
    }
    void quad(const dvec3& a, const dvec3& b, const dvec3& c, const dvec3& d) {
        tri(a, b, c);
        tri(a, c, d);
    }
    // Box with corners lo, hi, rotated by yaw about the vertical axis through its centre.
    void box(const dvec3& lo, const dvec3& hi, double yaw = 0.0) {
        const dvec3 centre = (lo + hi) * 0.5;
        double s, c;
        sin_cos(yaw, s, c);
        dvec3 p[8];
        for (int i = 0; i < 8; ++i) {
            const dvec3 q((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
            const dvec3 d = q - centre;
            p[i] = centre + dvec3(c * d.x + s * d.z, d.y, -s * d.x + c * d.z);
        }
        quad(p[0], p[2], p[3], p[1]);  // -z
        quad(p[4], p[5], p[7], p[6]);  // +z
        quad(p[0], p[4], p[6], p[2]);  // -x
        quad(p[1], p[3], p[7], p[5]);  // +x
        quad(p[0], p[1], p[5], p[4]);  // -y
        quad(p[2], p[6], p[7], p[3]);  // +y
    }
    // A quad a-b-c-d covered twice by fans of long slivers, one from a and one from c, that
    // cross each other: 4k triangles, like exported architectural floors and walls.
    void crossing_fans(const dvec3& a, const dvec3& b, const dvec3& c, const dvec3& d, int k) {
        auto fan = [&](const dvec3& apex, const dvec3& p0, const dvec3& p1, const dvec3& p2) {
            for (int i = 0; i < k; ++i)
                tri(apex, glm::mix(p0, p1, double(i) / k), glm::mix(p0, p1, double(i + 1) / k));
            for (int i = 0; i < k; ++i)
                tri(apex, glm::mix(p1, p2, double(i) / k), glm::mix(p1, p2, double(i + 1) / k));
        };
        fan(a, b, c, d);
        fan(c, d, a, b);
    }
    // Open cylinder along +y: 2 * sides * rings triangles.
    void cylinder(const dvec3& base, double radius, double height, int sides, int rings) {
        for (int j = 0; j < rings; ++j) {
            const double y0 = base.y + height * j / rings, y1 = base.y + height * (j + 1) / rings;
            for (int i = 0; i < sides; ++i) {
                double s0, c0, s1, c1;
                sin_cos(2 * kPi * i / sides, s0, c0);
                sin_cos(2 * kPi * (i + 1) / sides, s1, c1);
                const dvec3 a(base.x + radius * c0, y0, base.z + radius * s0);
                const dvec3 b(base.x + radius * c1, y0, base.z + radius * s1);
                const dvec3 cc(base.x + radius * c1, y1, base.z + radius * s1);
                const dvec3 d(base.x + radius * c0, y1, base.z + radius * s0);
                quad(a, b, cc, d);
            }
        }
    }
    // Half-ellipse arch in the plane spanned by `across` and +y, swept rectangular section
    // (radial thickness, depth along `axis`): 8 * segments triangles.
    void arch(const dvec3& centre, const dvec3& across, const dvec3& axis, double a, double b,
              double thickness, double depth, int segments) {
        const dvec3 up(0, 1, 0);
        auto corner = [&](int j, double dr, double dz) {
            double s, c;
            sin_cos(kPi * j / segments, s, c);
            return centre + across * ((a + dr) * c) + up * ((b + dr) * s) + axis * dz;
        };
        const double t = thickness / 2, h = depth / 2;
        for (int j = 0; j < segments; ++j) {
            const dvec3 inner_front0 = corner(j, -t, h), outer_front0 = corner(j, t, h);
            const dvec3 outer_back0 = corner(j, t, -h), inner_back0 = corner(j, -t, -h);
            const dvec3 inner_front1 = corner(j + 1, -t, h), outer_front1 = corner(j + 1, t, h);
            const dvec3 outer_back1 = corner(j + 1, t, -h), inner_back1 = corner(j + 1, -t, -h);
            quad(inner_front0, outer_front0, outer_front1, inner_front1);
            quad(outer_back0, inner_back0, inner_back1, outer_back1);
            quad(outer_front0, outer_back0, outer_back1, outer_front1);
            quad(inner_back0, inner_front0, inner_front1, inner_back1);
        }
    }
};

uint64_t or_default(uint64_t n, const char* kind) { return n ? n : default_triangles(kind); }

// A random triangle of about `size` around `centre`, never degenerate.
void random_triangle(Rng& rng, Mesh& m, const dvec3& centre, double size) {
    for (;;) {
        const dvec3 a = centre + rng.direction() * size;
        const dvec3 b = centre + rng.direction() * size;
        const dvec3 c = centre + rng.direction() * size;
        const double area2 = glm::length(glm::cross(b - a, c - a));
        if (area2 > 0.1 * size * size) {
            m.tri(a, b, c);
            return;
        }
    }
}

// Latitude-longitude sphere with shared (jittered) vertices: 4 r (r - 1) triangles for
// r rings and 2 r sectors.
TriangleSoup sphere(Rng& rng, uint64_t target, const dvec3& centre, double radius, double jitter) {
    const int rings = std::max(2, int(std::lround((1 + std::sqrt(1.0 + double(target))) / 2)));
    const int sectors = 2 * rings;
    std::vector<dvec3> v;
    v.reserve(size_t((rings + 1) * sectors));
    for (int i = 0; i <= rings; ++i) {
        double st, ct;
        sin_cos(kPi * i / rings, st, ct);
        for (int j = 0; j < sectors; ++j) {
            double sp, cp;
            sin_cos(2 * kPi * j / sectors, sp, cp);
            const dvec3 n(st * cp, ct, st * sp);
            const double r = radius + rng.uniform(-jitter, jitter);
            v.push_back(centre + n * r);
        }
    }
    Mesh m;
    auto at = [&](int i, int j) { return v[size_t(i * sectors + (j % sectors))]; };
    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < sectors; ++j) {
            if (i > 0) m.tri(at(i, j), at(i + 1, j), at(i, j + 1));
            if (i < rings - 1) m.tri(at(i, j + 1), at(i + 1, j), at(i + 1, j + 1));
        }
    return m.out;
}

}  // namespace

TriangleSoup hairball(uint64_t seed, uint64_t target) {
    target = or_default(target, "hairball");
    Rng rng(seed);
    constexpr int sides = 6;
    constexpr uint64_t per_segment = 2 * sides;
    constexpr uint64_t segments_per_tube = 48;
    const uint64_t segments = std::max<uint64_t>(1, (target + per_segment / 2) / per_segment);
    const uint64_t tubes = std::max<uint64_t>(1, (segments + segments_per_tube / 2) / segments_per_tube);
    const double radius = 0.004;  // thin against the unit ball, as the original's hairs are

    double ring_s[sides], ring_c[sides];
    for (int k = 0; k < sides; ++k) sin_cos(2 * kPi * k / sides, ring_s[k], ring_c[k]);

    Mesh m;
    m.out.reserve(segments * per_segment);
    std::vector<dvec3> prev(sides), next(sides);
    for (uint64_t t = 0; t < tubes; ++t) {
        const uint64_t n = segments / tubes + (t < segments % tubes ? 1 : 0);
        const double length = rng.uniform(1.5, 3.0);
        const double step = length / double(n);
        dvec3 p = rng.in_ball(0.85);
        dvec3 d = rng.direction();
        // Curvature: the tangent turns about a slowly drifting axis, which keeps curves smooth.
        dvec3 turn = rng.in_ball(6.0);
        // Frame by parallel transport, so the tube does not twist.
        const dvec3 helper = std::abs(d.x) < 0.6 ? dvec3(1, 0, 0) : dvec3(0, 1, 0);
        dvec3 normal = glm::normalize(glm::cross(d, helper));
        auto ring = [&](std::vector<dvec3>& r) {
            const dvec3 binormal = glm::cross(d, normal);
            for (int k = 0; k < sides; ++k) r[size_t(k)] = p + (normal * ring_c[k] + binormal * ring_s[k]) * radius;
        };
        ring(prev);
        for (uint64_t i = 0; i < n; ++i) {
            const dvec3 drift = rng.in_ball(8.0 * step);
            turn += drift;
            const double rate = glm::length(turn);
            if (rate > 10.0) turn *= 10.0 / rate;  // bounded curvature: at most 10 rad per unit length
            d = glm::normalize(d + glm::cross(turn, d) * step);
            const double r = glm::length(p);
            if (r > 0.8) d = glm::normalize(d - p * ((r - 0.8) * 40.0 * step));  // stay inside
            p += d * step;
            const dvec3 projected = normal - d * glm::dot(normal, d);
            if (glm::dot(projected, projected) > 1e-12) {
                normal = glm::normalize(projected);
            } else {  // the tangent swung onto the old normal: start a fresh frame
                const dvec3 axis = std::abs(d.x) < 0.6 ? dvec3(1, 0, 0) : dvec3(0, 1, 0);
                normal = glm::normalize(glm::cross(d, axis));
            }
            ring(next);
            for (int k = 0; k < sides; ++k) {
                const int k1 = (k + 1) % sides;
                m.quad(prev[size_t(k)], prev[size_t(k1)], next[size_t(k1)], next[size_t(k)]);
            }
            std::swap(prev, next);
        }
    }
    return m.out;
}

TriangleSoup interior(uint64_t seed, uint64_t target) {
    target = or_default(target, "interior");
    Rng rng(seed);
    Mesh m;
    // Hall 60 x 16 x 24 (x, y up, z), a gallery storey at y = 7, column rows at z = +-8.
    const double X = 30, Z = 12, H = 16, gallery = 7;

    m.crossing_fans({-X, 0, -Z}, {X, 0, -Z}, {X, 0, Z}, {-X, 0, Z}, 8);  // floor
    m.crossing_fans({-X, H, -Z}, {-X, H, Z}, {X, H, Z}, {X, H, -Z}, 8);  // ceiling
    for (double z : {-Z, Z}) m.crossing_fans({-X, 0, z}, {X, 0, z}, {X, H, z}, {-X, H, z}, 6);
    for (double x : {-X, X}) m.crossing_fans({x, 0, -Z}, {x, 0, Z}, {x, H, Z}, {x, H, -Z}, 4);
    for (double z : {-Z + 0.05, Z - 0.05})
        for (double y : {1.0, 6.8, 14.0})  // trims: 60 x 0.25 slivers along the long walls
            m.quad({-X, y, z}, {X, y, z}, {X, y + 0.25, z}, {-X, y + 0.25, z});
    for (double z : {-Z + 0.1, Z - 0.1})
        for (int i = 0; i < 6; ++i) {  // crossing braces on the upper walls
            const double x0 = -X + 10.0 * i, x1 = x0 + 10.0;
            m.tri({x0, 8.0, z}, {x1, 15.0, z}, {x1 - 0.3, 15.0, z});
            m.tri({x1, 8.0, z}, {x0, 15.0, z}, {x0 + 0.3, 15.0, z});
        }
    for (double s : {-1.0, 1.0}) {  // gallery slabs and rails, 60 m long
        m.box({-X, gallery - 0.3, std::min(s * 7.6, s * Z)}, {X, gallery, std::max(s * 7.6, s * Z)});
        m.box({-X, gallery + 0.9, std::min(s * 7.6, s * 7.75)}, {X, gallery + 1.05, std::max(s * 7.6, s * 7.75)});
    }
    for (int i = 0; i < 14; ++i) {  // stairs up to the gallery along the end wall
        const double top = (i + 1) * (gallery - 0.3) / 14;
        m.box({-X + 0.2, 0, -7.0 + i}, {-X + 2.2, top, -6.0 + i});
    }
    for (int i = 0; i < 24; ++i) {  // benches, placed by the seed
        const double x = rng.uniform(-24, 24);
        const double z = rng.uniform(-6, 6);
        const double yaw = rng.uniform(0, kPi);
        m.box({x - 1.0, 0, z - 0.25}, {x + 1.0, 0.45, z + 0.25}, yaw);
    }

    // Detail scales with the target: 35% to column shafts, 25% to arches, curtains take the rest.
    const double t = double(target);
    const int columns = 2 * 2 * 14, arches = 2 * 2 * 13 + 14;
    const double per_column = 0.35 * t / columns;
    const int sides = std::clamp(int(std::lround(std::sqrt(per_column / 4))), 6, 256);
    const int rings = std::max(1, int(per_column / (2 * sides)));
    const int arch_segments = std::clamp(int(0.25 * t / arches / 8), 4, 4096);
    for (double z : {-8.0, 8.0})
        for (int i = 0; i < 14; ++i) {
            const double x = -26.0 + 4.0 * i;
            for (double y0 : {0.0, gallery}) {
                const double y1 = y0 + (y0 == 0.0 ? gallery - 0.3 : 7.0);
                m.box({x - 0.6, y0, z - 0.6}, {x + 0.6, y0 + 0.4, z + 0.6});
                m.box({x - 0.6, y1 - 0.4, z - 0.6}, {x + 0.6, y1, z + 0.6});
                m.cylinder({x, y0 + 0.4, z}, 0.4, y1 - y0 - 0.8, sides, rings);
            }
            if (i < 13)
                for (double yc : {4.4, gallery + 5.0})
                    m.arch({x + 2.0, yc, z}, {1, 0, 0}, {0, 0, 1}, 2.0, 2.0, 0.3, 0.8, arch_segments);
        }
    for (int i = 0; i < 14; ++i)  // transverse ribs across the nave, up to the ceiling
        m.arch({-26.0 + 4.0 * i, 14.0, 0}, {0, 0, 1}, {1, 0, 0}, 8.0, 1.85, 0.3, 0.5, arch_segments);

    // Curtains in the lower bays, q quads each, the last row partial so the total is exact.
    const int64_t rest = int64_t(target) - int64_t(m.out.size());
    if (rest > 0) {
        const uint64_t quads = uint64_t(rest) / 2;
        const int curtains = 2 * 13;
        for (int c = 0; c < curtains; ++c) {
            const uint64_t q = quads / curtains + (uint64_t(c) < quads % curtains ? 1 : 0);
            if (q == 0) continue;
            const double side = c < 13 ? -1.0 : 1.0;
            const double x0 = -26.0 + 4.0 * (c % 13) + 0.5, width = 3.0;
            const double z0 = side * 9.0, top = gallery - 0.4, height = 5.4;
            const uint64_t cols = std::max<uint64_t>(1, uint64_t(std::lround(std::sqrt(double(q) * width / height))));
            const uint64_t rows = q / cols + (q % cols ? 1 : 0);
            const double folds = rng.uniform(3.0, 7.0);
            const double phase = rng.uniform(0.0, 2 * kPi);
            const double amplitude = rng.uniform(0.08, 0.2);
            auto vertex = [&](uint64_t i, uint64_t j) {
                const double u = double(i) / double(cols), v = double(j) / double(rows);
                const double wave = det_sin(2 * kPi * folds * u + phase) * amplitude * (1.0 + v);
                return dvec3(x0 + width * u + 0.1 * v * wave, top - height * v, z0 + wave);
            };
            uint64_t left = q;
            for (uint64_t j = 0; j < rows; ++j)
                for (uint64_t i = 0; i < cols && left > 0; ++i, --left)
                    m.quad(vertex(i, j), vertex(i + 1, j), vertex(i + 1, j + 1), vertex(i, j + 1));
        }
        if (rest % 2)  // a pennant on the end wall makes an odd target exact
            m.tri({X - 0.05, 12.0, -1.0}, {X - 0.05, 12.0, 1.0}, {X - 0.05, 10.0, 0.0});
    }
    return m.out;
}

TriangleSoup copies(uint64_t seed, uint64_t count) {
    count = or_default(count, "copies");
    Rng rng(seed);
    Mesh one;
    random_triangle(rng, one, {0, 0, 0}, 1.0);
    return TriangleSoup(count, one.out[0]);
}

TriangleSoup degenerate(uint64_t seed, uint64_t count) {
    count = or_default(count, "degenerate");
    Rng rng(seed);
    // Integer coordinates keep collinear points exactly collinear in float.
    auto int_point = [&](int64_t r) {
        const double x = double(rng.integer(-r, r));
        const double y = double(rng.integer(-r, r));
        const double z = double(rng.integer(-r, r));
        return dvec3(x, y, z);
    };
    Mesh m;
    for (uint64_t i = 0; i < count; ++i) {
        switch (i % 3) {
            case 0: {  // point: three equal vertices
                const dvec3 p = int_point(100);
                m.tri(p, p, p);
                break;
            }
            case 1: {  // collinear: p + a d, sometimes with two equal vertices
                const dvec3 p = int_point(100);
                dvec3 d;
                do d = int_point(3); while (d == dvec3(0));
                const double a = double(rng.integer(1, 10));
                const double b = (i % 2) ? a : double(rng.integer(-10, 10));
                m.tri(p, p + d * a, p + d * b);
                break;
            }
            default:
                random_triangle(rng, m, int_point(100), 5.0);
                break;
        }
    }
    // Mix the three kinds so that no builder sees them grouped.
    for (uint64_t i = count; i > 1; --i) std::swap(m.out[i - 1], m.out[rng.below(i)]);
    return m.out;
}

TriangleSoup coplanar(uint64_t seed, uint64_t count) {
    count = or_default(count, "coplanar");
    Rng rng(seed);
    Mesh m;
    for (uint64_t i = 0; i < count; ++i) {
        const double size = rng.uniform(0.01, 0.3);
        dvec3 c = rng.in_cube(-1, 1);
        c.z = 0;
        for (;;) {
            dvec3 v[3];
            for (dvec3& p : v) {
                const double x = rng.uniform(-size, size);
                const double y = rng.uniform(-size, size);
                p = c + dvec3(x, y, 0.0);
                p.z = 0.0;  // +0.0 exactly
            }
            if (std::abs(glm::cross(v[1] - v[0], v[2] - v[0]).z) > 0.05 * size * size) {
                m.tri(v[0], v[1], v[2]);
                break;
            }
        }
    }
    return m.out;
}

namespace {
TriangleSoup scaled_cloud(uint64_t seed, uint64_t count, double scale) {
    Rng rng(seed);
    Mesh m;
    for (uint64_t i = 0; i < count; ++i) {
        // Built at unit scale, scaled once: 1e30 * x and 1e-30 * x stay normal floats.
        Mesh unit;
        const dvec3 centre = rng.in_cube(-1, 1);
        const double size = rng.uniform(0.05, 0.3);
        random_triangle(rng, unit, centre, size);
        const Triangle& t = unit.out[0];
        m.tri(dvec3(t.v[0]) * scale, dvec3(t.v[1]) * scale, dvec3(t.v[2]) * scale);
    }
    return m.out;
}
}  // namespace

TriangleSoup huge(uint64_t seed, uint64_t count) { return scaled_cloud(seed, or_default(count, "huge"), 1e30); }

TriangleSoup tiny(uint64_t seed, uint64_t count) { return scaled_cloud(seed, or_default(count, "tiny"), 1e-30); }

TriangleSoup far(uint64_t seed, uint64_t count) {
    // Between 2^23 and 2^24 the float spacing is 1: a radius of 500 keeps every vertex distinct.
    Rng rng(seed);
    return sphere(rng, or_default(count, "far"), dvec3(1e7), 500.0, 2.0);
}

TriangleSoup far_collapsed(uint64_t seed, uint64_t count) {
    // Radius 2 against a spacing of 1: vertices snap to a few lattice points, so many
    // triangles lose an edge or collapse to a point.
    Rng rng(seed);
    return sphere(rng, or_default(count, "far_collapsed"), dvec3(1e7 + 0.37, 1e7 - 0.21, 1e7 + 0.05), 2.0, 0.1);
}

TriangleSoup mixed_scales(uint64_t seed, uint64_t count) {
    count = or_default(count, "mixed_scales");
    Rng rng(seed);
    Mesh m;
    for (uint64_t i = 0; i < count; ++i) {
        // A random decade times a uniform mantissa (no libm pow); the first two pin the
        // range's ends. Each triangle sits within 20 of its own size from the origin so that
        // float keeps its shape.
        static const double decades[] = {1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1e0,
                                         1e1,  1e2,  1e3,  1e4,  1e5,  1e6};
        double size;
        if (i == 0) {
            size = decades[0];
        } else if (i == 1) {
            size = decades[12];
        } else {
            const uint64_t decade = rng.below(12);
            size = decades[decade] * rng.uniform(1.0, 10.0);
        }
        const dvec3 dir = rng.direction();
        const double dist = rng.uniform(0.0, 20.0);
        random_triangle(rng, m, dir * (dist * size), size);
    }
    return m.out;
}

TriangleSoup spanning(uint64_t seed, uint64_t count) {
    count = or_default(count, "spanning");
    Rng rng(seed);
    Mesh m;
    const uint64_t slivers = std::min<uint64_t>(16, std::max<uint64_t>(1, count / 8));
    // Slivers from one corner of [-1, 1]^3 to the opposite one, along all four diagonals.
    for (uint64_t i = 0; i < slivers; ++i) {
        const double sx = (i & 1) ? 1.0 : -1.0, sy = (i & 2) ? 1.0 : -1.0;
        const dvec3 a = dvec3(-sx, -sy, -1.0) + rng.in_cube(-0.01, 0.01);
        const dvec3 b = dvec3(sx, sy, 1.0) + rng.in_cube(-0.01, 0.01);
        const dvec3 c = a + rng.direction() * 0.05;
        m.tri(a, b, c);
    }
    for (uint64_t i = slivers; i < count; ++i) random_triangle(rng, m, rng.in_cube(-0.98, 0.98), 0.01);
    return m.out;
}

TriangleSoup single(uint64_t seed, uint64_t count) {
    (void)count;  // always one
    Rng rng(seed);
    Mesh m;
    random_triangle(rng, m, {0, 0, 0}, 1.0);
    return m.out;
}

namespace {
struct Kind {
    const char* name;
    TriangleSoup (*make)(uint64_t, uint64_t);
    uint64_t default_count;
};
const Kind kKinds[] = {
    {"hairball", hairball, 200000},    {"interior", interior, 100000},
    {"copies", copies, 1000},          {"degenerate", degenerate, 999},
    {"coplanar", coplanar, 2000},      {"huge", huge, 1000},
    {"tiny", tiny, 1000},              {"far", far, 960},
    {"far_collapsed", far_collapsed, 960}, {"mixed_scales", mixed_scales, 2000},
    {"spanning", spanning, 2000},      {"single", single, 1},
};

const Kind& find_kind(const std::string& kind) {
    for (const Kind& k : kKinds)
        if (kind == k.name) return k;
    std::string valid;
    for (const Kind& k : kKinds) valid += std::string(valid.empty() ? "" : ", ") + k.name;
    throw std::invalid_argument("unknown scene kind \"" + kind + "\"; valid kinds: " + valid);
}
}  // namespace

std::vector<std::string> generator_kinds() {
    std::vector<std::string> names;
    for (const Kind& k : kKinds) names.push_back(k.name);
    return names;
}

uint64_t default_triangles(const std::string& kind) { return find_kind(kind).default_count; }

TriangleSoup generate(const std::string& kind, uint64_t seed, uint64_t target_triangles) {
    return find_kind(kind).make(seed, target_triangles);
}

}  // namespace scene
