// What the AO kernel (ao.cl) and the CPU reference (render/ao_math.h, render/traversal.h)
// share, written once: the shape of the kernel's work, the traversal's cull slack, and the
// per-pixel maths (counter-based random numbers, the primary ray, the AO ray's origin offset
// and its cosine-weighted direction). It compiles as OpenCL C and as C++; only +, -, *, /
// and sqrt appear (no sin/cos, whose last bits differ between libm and the OpenCL library),
// and contraction is off on both sides (ao.cl's FP_CONTRACT pragma, the build's
// -ffp-contract=off), so both trace bitwise the same rays.
#ifndef SBVH_RENDER_KERNELS_AO_COMMON_H
#define SBVH_RENDER_KERNELS_AO_COMMON_H

#ifdef __OPENCL_VERSION__
typedef uint uint32_t;
#define make_float3(x, y, z) ((float3)((x), (y), (z)))
#else
#include <glm/vec3.hpp>

#include <cmath>
#include <cstdint>

namespace rt {

using float3 = glm::vec3;
inline float3 make_float3(float x, float y, float z) { return float3(x, y, z); }
using std::copysign;
using std::fabs;
using std::fmax;
using std::isinf;
using std::sqrt;
#endif

// One work-item renders a block of AO_BLOCK_W x AO_BLOCK_H pixels: their primary rays form
// one packet of AO_PACKET, then each hit pixel traces its AO rays AO_PACKET at a time.
#define AO_BLOCK_W 4
#define AO_BLOCK_H 2
#define AO_PACKET 8

// Nodes and triangles are culled against the best hit so far times this, not the best hit
// itself: a box entry rounded a few ulps past the hit of a triangle inside it must not make
// the result depend on the order in which the triangles were found.
#define AO_CULL_SCALE (1.0f + 0x1p-18f)

// Up to this many disk proposals; past it the sample falls back to the normal itself.
#define AO_MAX_DISK_TRIES 16

// PCG's RXS-M-XS output permutation of an LCG step (O'Neill 2014), as a 32-bit hash.
inline uint32_t pcg_hash(uint32_t v) {
    const uint32_t state = v * 747796405u + 2891336453u;
    const uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// The stream of AO sample `sample` of pixel `pixel`: nested hashes, so that neighbouring
// pixels and samples do not share correlated states.
inline uint32_t sample_state(uint32_t pixel, uint32_t sample, uint32_t seed) {
    return pcg_hash(pixel ^ pcg_hash(sample ^ pcg_hash(seed)));
}

// Next uniform in [0, 1): 24 random bits scaled exactly.
inline float next_float(uint32_t* state) {
    *state = pcg_hash(*state);
    return (float)(*state >> 8) * (1.0f / 16777216.0f);
}

inline float3 normalized(float3 v) {
    const float len = sqrt(v.x * v.x + v.y * v.y + v.z * v.z);
    return make_float3(v.x / len, v.y / len, v.z / len);
}

// Pixel (x, y), y = 0 the top row: normalize(corner + (x + 0.5) dx + (y + 0.5) dy).
inline float3 primary_direction(float3 corner, float3 dx, float3 dy, int x, int y) {
    const float fx = (float)x + 0.5f, fy = (float)y + 0.5f;
    return normalized(make_float3(corner.x + fx * dx.x + fy * dy.x, corner.y + fx * dx.y + fy * dy.y,
                                  corner.z + fx * dx.z + fy * dy.z));
}

// Cosine-weighted direction about the unit normal n (Malley's method: a uniform point on
// the unit disk, by rejection, lifted to the hemisphere), in the orthonormal basis of
// Duff et al. 2017.
inline float3 cosine_direction(float3 n, uint32_t* state) {
    float x = 0.0f, y = 0.0f;
    for (int i = 0; i < AO_MAX_DISK_TRIES; ++i) {
        const float px = 2.0f * next_float(state) - 1.0f;
        const float py = 2.0f * next_float(state) - 1.0f;
        if (px * px + py * py < 1.0f) {
            x = px;
            y = py;
            break;
        }
    }
    const float z = sqrt(fmax(0.0f, 1.0f - x * x - y * y));
    const float sign = copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float b = n.x * n.y * a;
    const float3 t = make_float3(1.0f + sign * n.x * n.x * a, sign * b, -sign * n.x);
    const float3 s = make_float3(b, sign + n.y * n.y * a, -n.y);
    return make_float3(x * t.x + y * s.x + z * n.x, x * t.y + y * s.y + z * n.y, x * t.z + y * s.z + z * n.z);
}

// Unit geometric normal of (a, b, c), turned to face against `dir` (towards the side the
// ray came from). A degenerate triangle gets -dir.
inline float3 facing_normal(float3 a, float3 b, float3 c, float3 dir) {
    const float3 e1 = make_float3(b.x - a.x, b.y - a.y, b.z - a.z);
    const float3 e2 = make_float3(c.x - a.x, c.y - a.y, c.z - a.z);
    float3 n = make_float3(e1.y * e2.z - e1.z * e2.y, e1.z * e2.x - e1.x * e2.z, e1.x * e2.y - e1.y * e2.x);
    const float len2 = n.x * n.x + n.y * n.y + n.z * n.z;
    if (!(len2 > 0.0f) || isinf(len2)) return make_float3(-dir.x, -dir.y, -dir.z);
    n = normalized(n);
    if (n.x * dir.x + n.y * dir.y + n.z * dir.z > 0.0f) n = make_float3(-n.x, -n.y, -n.z);
    return n;
}

// AO ray origin: the hit point moved off the surface along the facing normal, by an amount
// that grows with the hit point's magnitude and its distance t from the primary ray's
// origin (the two sources of error in org + t * dir), plus a floor set by the scene's size.
inline float3 offset_origin(float3 org, float3 dir, float t, float3 n, float eps_floor) {
    const float3 p = make_float3(org.x + t * dir.x, org.y + t * dir.y, org.z + t * dir.z);
    const float m = fmax(fmax(fabs(p.x), fabs(p.y)), fabs(p.z));
    const float eps = 1e-5f * (m + t) + eps_floor;
    return make_float3(p.x + eps * n.x, p.y + eps * n.y, p.z + eps * n.z);
}

#ifndef __OPENCL_VERSION__
}  // namespace rt
#endif

#endif
