// Ambient occlusion over a 2-wide BVH (render/gpu_bvh.h), OpenCL C 1.2.
// Kernel `ao`: one work-item per 4 x 2 pixel block; the block's primary rays (closest hit)
// form one packet of 8, then each hit pixel traces its `spp` AO rays (any hit) in packets
// of 8 that share the pixel's AO origin. Kernel `trace`: the host's rays through the same
// traversal, for tests. The per-pixel maths is ao_common.h, which the CPU reference compiles
// too; the intersection tests repeat core/intersect.h operation for operation, so that the
// CPU reference (render/traversal.h) computes the same bits; change those together. The
// host splices ao_common.h in where it is included, and builds with
// -cl-fp32-correctly-rounded-divide-sqrt and STACK_SIZE >= tree depth + 2.
//
// Where the time goes (PoCL 3.1, 2 cores, 512x512, 16 spp): about 70% in the AO packets'
// traversal (the box tests are inlined there), 10-15% in their triangle tests, 5-8% in the
// primary packets, the rest in sampling and work-group glue. Going from single rays to
// packets gave about 3x; the box maths is vector code, so node fetches (cache misses on
// large trees such as the dragon) are what remains.

#pragma OPENCL FP_CONTRACT OFF
#pragma OPENCL EXTENSION cl_khr_fp64 : enable

#ifndef STACK_SIZE
#define STACK_SIZE 64
#endif

#include "ao_common.h"

#define PACKET AO_PACKET

// ---- intersection (core/intersect.h) for packets ---------------------------------------
// The rays of a packet share their origin (a block's primary rays, a pixel's AO rays), one
// per float8 lane: per box, the offsets from the origin and the growth of intersect_box()
// are the same for every lane and computed once; only the slab distances are per lane.
// Every lane evaluates exactly intersect_box() and intersect_triangle() with tmin = 0.

// Box maths never sees NaN on a valid tree (finite boxes; axes without motion are replaced
// by +-inf before any comparison), so plain compare-and-pick maxima, one instruction each,
// stand in for fmax/fmin and their NaN handling.
#define MAX(a, b) select((b), (a), (a) > (b))
#define MIN(a, b) select((b), (a), (a) < (b))
#define BOX_GROW 0x1p-17f          /* kReachUlps * 2 * unit roundoff */
#define BOX_WIDEN 0x1.800004p-22f  /* 2 * gamma(3), as the C++ constant rounds */

typedef struct {
    float8 inv_x, inv_y, inv_z;
    int8 flat_x, flat_y, flat_z;         // isinf(inv): no motion along that axis
    bool any_flat;
    int8 kx1, kx2, ky1, ky2, kz1, kz2;   // masks k == 1, k == 2 of the permutation
    float8 sx, sy, sz;
} Packet;

inline float8 pick(float3 v, int8 is1, int8 is2) {
    return select(select((float8)(v.x), (float8)(v.y), is1), (float8)(v.z), is2);
}

inline float8 pick8(float8 x, float8 y, float8 z, int8 k) { return select(select(x, y, k == 1), z, k == 2); }

inline Packet make_packet(float8 dx, float8 dy, float8 dz) {
    Packet p;
    p.inv_x = 1.0f / dx;
    p.inv_y = 1.0f / dy;
    p.inv_z = 1.0f / dz;
    p.flat_x = isinf(p.inv_x);
    p.flat_y = isinf(p.inv_y);
    p.flat_z = isinf(p.inv_z);
    p.any_flat = any(p.flat_x | p.flat_y | p.flat_z);
    const float8 ax = fabs(dx), ay = fabs(dy), az = fabs(dz);
    const int8 kz = select(select((int8)(2), (int8)(1), ay > az), select((int8)(2), (int8)(0), ax > az), ax > ay);
    int8 kx = select(kz + 1, (int8)(0), kz == 2);
    int8 ky = select(kx + 1, (int8)(0), kx == 2);
    const float8 d_kz = pick8(dx, dy, dz, kz);
    const int8 neg = d_kz < 0.0f;
    const int8 kx0 = kx;
    kx = select(kx, ky, neg);
    ky = select(ky, kx0, neg);
    p.kx1 = kx == 1;
    p.kx2 = kx == 2;
    p.ky1 = ky == 1;
    p.ky2 = ky == 2;
    p.kz1 = kz == 1;
    p.kz2 = kz == 2;
    p.sx = pick8(dx, dy, dz, kx) / d_kz;
    p.sy = pick8(dx, dy, dz, ky) / d_kz;
    p.sz = 1.0f / d_kz;
    return p;
}

// One slab of intersect_box() for all lanes. For lanes that move along the axis (inv
// finite and nonzero, d_lo <= d_hi) min/max of the two plane distances are the entry and
// exit picked by the direction's sign; the rare packet with a lane that does not move
// along some axis takes the general path.
inline void packet_slab(float d_lo, float d_hi, float8 inv, int8 flat, bool any_flat, float8* t_near,
                        float8* t_far, int8* out) {
    const float8 ta = d_lo * inv, tb = d_hi * inv;
    float8 t0 = MIN(ta, tb), t1 = MAX(ta, tb);
    if (any_flat) {
        t0 = select(t0, (float8)(-INFINITY), flat);
        t1 = select(t1, (float8)(INFINITY), flat);
        if (!(d_lo <= 0.0f && d_hi >= 0.0f)) *out |= flat;
    }
    *t_near = MAX(*t_near, t0);
    *t_far = MIN(*t_far, t1);
}

// Lanes of `live` whose ray enters child `side` of `node` within (0, tmax): intersect_box()
// per lane, the slab test grown by 64 ulps of the box's reach from the origin and widened
// by 2 gamma(3), so that it never culls a box holding a triangle that intersect_triangle()
// hits. *gap: squared distance from the shared origin to the box, which orders the
// children near first.
inline __attribute__((always_inline)) int8 packet_box(const __global float* node, int side, float3 org,
                                                      const Packet* p, float8 tmax, int8 live, float* gap) {
    const float3 lo = vload3(0, node + 3 * side), hi = vload3(0, node + 8 + 3 * side);
    const float3 dl = lo - org, dh = hi - org;
    const float3 outside = MAX(MAX(dl, -dh), (float3)(0.0f));
    *gap = dot(outside, outside);
    if (lo.x > hi.x || lo.y > hi.y || lo.z > hi.z) return (int8)(0);
    const float3 a = MAX(fabs(dl), fabs(dh));
    const float grow = BOX_GROW * MAX(0.0f, MAX(MAX(a.x, a.y), a.z));
    const float3 d_lo = dl - grow, d_hi = dh + grow;
    float8 t_near = (float8)(-INFINITY), t_far = (float8)(INFINITY);
    int8 out = (int8)(0);
    packet_slab(d_lo.x, d_hi.x, p->inv_x, p->flat_x, p->any_flat, &t_near, &t_far, &out);
    packet_slab(d_lo.y, d_hi.y, p->inv_y, p->flat_y, p->any_flat, &t_near, &t_far, &out);
    packet_slab(d_lo.z, d_hi.z, p->inv_z, p->flat_z, p->any_flat, &t_near, &t_far, &out);
    t_near -= fabs(t_near) * BOX_WIDEN;
    t_far += fabs(t_far) * BOX_WIDEN;
    // intersect_box()'s clamps to [tmin, tmax] = [0, tmax]; NaN cannot occur here.
    const float8 enter = MAX(t_near, (float8)(0.0f)), leave = MIN(t_far, tmax);
    return live & ~out & (enter <= leave);
}

// Lanes of `live` that hit the triangle at v within (0, tmax), at distances *t_out:
// intersect_triangle() per lane.
inline int8 packet_triangle(const __global float* v, float3 org, const Packet* p, float8 tmax, int8 live,
                            float8* t_out) {
    const float3 A = vload3(0, v) - org, B = vload3(0, v + 4) - org, C = vload3(0, v + 8) - org;
    const float8 az = pick(A, p->kz1, p->kz2), bz = pick(B, p->kz1, p->kz2), cz = pick(C, p->kz1, p->kz2);
    const float8 Ax = pick(A, p->kx1, p->kx2) - p->sx * az, Ay = pick(A, p->ky1, p->ky2) - p->sy * az;
    const float8 Bx = pick(B, p->kx1, p->kx2) - p->sx * bz, By = pick(B, p->ky1, p->ky2) - p->sy * bz;
    const float8 Cx = pick(C, p->kx1, p->kx2) - p->sx * cz, Cy = pick(C, p->ky1, p->ky2) - p->sy * cz;
    float8 U = Cx * By - Cy * Bx;
    float8 V = Ax * Cy - Ay * Cx;
    float8 W = Bx * Ay - By * Ax;
    const int8 zero = (U == 0.0f) | (V == 0.0f) | (W == 0.0f);
    if (any(zero & live)) {
        const double8 ax = convert_double8(Ax), ay = convert_double8(Ay), bx = convert_double8(Bx);
        const double8 by = convert_double8(By), cx = convert_double8(Cx), cy = convert_double8(Cy);
        U = select(U, convert_float8(cx * by - cy * bx), zero);
        V = select(V, convert_float8(ax * cy - ay * cx), zero);
        W = select(W, convert_float8(bx * ay - by * ax), zero);
    }
    const int8 inside = ~(((U < 0.0f) | (V < 0.0f) | (W < 0.0f)) & ((U > 0.0f) | (V > 0.0f) | (W > 0.0f)));
    const float8 det = U + V + W;
    const float8 T = U * (p->sz * az) + V * (p->sz * bz) + W * (p->sz * cz);
    const float8 t = T * (1.0f / det);
    *t_out = t;
    return live & inside & (det != 0.0f) & (t > 0.0f) & (t < tmax);
}

// ---- traversal -------------------------------------------------------------------------

// The kernel's one traversal, for the lanes of `active` (a single ray is a packet with one
// live lane). With any_hit false: each lane's closest hit in (0, tmax), ties to the smaller
// triangle id, in *t_hit and *slot (the hit's index in `tris`, -1 for a miss). With any_hit
// true: the lanes blocked in (0, tmax). Either answer is a function of the set of triangles
// the lane hits (their smallest (t, id), or whether there is one), and every node that may
// hold such a triangle passes the lane's conservative box test, so it does not depend on the
// packet's or the tree's visiting order. Returns the lanes that hit. any_hit is a constant at
// both calls below, so each compiles to its own loop without the other's work.
inline __attribute__((always_inline)) int8 traverse(const __global float* nodes, const __global uint2* leaves,
                                                    const __global float4* tris, float3 org, const Packet* p,
                                                    float tmax, int8 active, bool any_hit, float8* t_hit,
                                                    int8* slot) {
    // Closest hit: the best (t, id) so far per lane. It starts at tmax with an id no triangle
    // beats, so that a hit must come before tmax.
    float8 best = (float8)(tmax);
    uint8 best_id = (uint8)(0u);
    int8 best_slot = (int8)(-1);
    int8 blocked = (int8)(0);  // any hit
    int stack[STACK_SIZE];
    int sp = 0;
    int cur = 0;
    for (;;) {
        const int8 live = any_hit ? active & ~blocked : active;
        if (cur >= 0) {
            const __global float* n = nodes + 16 * cur;
            const float8 limit = any_hit ? (float8)(tmax) : best * AO_CULL_SCALE;
            float g0, g1;
            const int8 h0 = packet_box(n, 0, org, p, limit, live, &g0);
            const int8 h1 = packet_box(n, 1, org, p, limit, live, &g1);
            const bool a0 = any(h0), a1 = any(h1);
            int c0 = as_int(n[6]), c1 = as_int(n[7]);
            if (a0 && a1) {
                if (g1 < g0) {
                    const int c = c0;
                    c0 = c1;
                    c1 = c;
                }
                stack[sp++] = c1;
                cur = c0;
                continue;
            }
            if (a0 || a1) {
                cur = a0 ? c0 : c1;
                continue;
            }
        } else {
            const uint2 leaf = leaves[~cur];
            int8 l = live;
            for (uint i = leaf.x; i < leaf.x + leaf.y; ++i) {
                const __global float* v = (const __global float*)(tris + 3 * i);
                float8 t;
                const int8 h = packet_triangle(v, org, p, any_hit ? (float8)(tmax) : best * AO_CULL_SCALE, l, &t);
                if (any_hit) {
                    blocked |= h;
                    l = active & ~blocked;
                    if (!any(l)) return blocked;
                } else if (any(h)) {
                    const uint id = as_uint(v[3]);
                    const int8 better = h & ((t < best) | ((t == best) & ((uint8)(id) < best_id)));
                    best = select(best, t, better);
                    best_id = select(best_id, (uint8)(id), better);
                    best_slot = select(best_slot, (int8)((int)i), better);
                }
            }
        }
        if (sp == 0) break;
        cur = stack[--sp];
    }
    *t_hit = best;
    *slot = best_slot;
    return any_hit ? blocked : best_slot >= 0;
}

inline void packet_closest(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                           float3 org, const Packet* p, float tmax, int8 active, float8* t_hit, int8* slot) {
    traverse(nodes, leaves, tris, org, p, tmax, active, false, t_hit, slot);
}

inline int8 packet_occluded(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                            float3 org, const Packet* p, float tmax, int8 active) {
    float8 t_unused;
    int8 slot_unused;
    return traverse(nodes, leaves, tris, org, p, tmax, active, true, &t_unused, &slot_unused);
}

// ---- kernels ---------------------------------------------------------------------------

// A work-item renders a block of pixels: their primary rays share the camera origin and
// form one packet; then each hit pixel traces its AO rays in packets.
__kernel void ao(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                 __global float* image, __global uchar* hits, float4 cam_origin, float4 cam_corner, float4 cam_dx,
                 float4 cam_dy, int width, int height, int spp, uint seed, float radius, float background,
                 float eps_floor) {
    const int x0 = (int)get_global_id(0) * AO_BLOCK_W, y0 = (int)get_global_id(1) * AO_BLOCK_H;
    if (x0 >= width || y0 >= height) return;
    const float3 org = cam_origin.xyz;

    // Lanes outside the image repeat the block's first pixel, masked off.
    float xs[PACKET], ys[PACKET], zs[PACKET];
    int inside[PACKET];
    for (int lane = 0; lane < PACKET; ++lane) {
        const int x = x0 + lane % AO_BLOCK_W, y = y0 + lane / AO_BLOCK_W;
        inside[lane] = x < width && y < height ? -1 : 0;
        const float3 d = primary_direction(cam_corner.xyz, cam_dx.xyz, cam_dy.xyz, inside[lane] ? x : x0,
                                            inside[lane] ? y : y0);
        xs[lane] = d.x;
        ys[lane] = d.y;
        zs[lane] = d.z;
    }
    const Packet primary = make_packet(vload8(0, xs), vload8(0, ys), vload8(0, zs));
    float8 t8;
    int8 slot8;
    packet_closest(nodes, leaves, tris, org, &primary, INFINITY, vload8(0, inside), &t8, &slot8);
    float ts[PACKET];
    int slots[PACKET];
    vstore8(t8, 0, ts);
    vstore8(slot8, 0, slots);

    for (int lane = 0; lane < PACKET; ++lane) {
        if (!inside[lane]) continue;
        const uint pixel = (uint)(y0 + lane / AO_BLOCK_W) * (uint)width + (uint)(x0 + lane % AO_BLOCK_W);
        if (slots[lane] < 0) {
            image[pixel] = background;
            hits[pixel] = 0;
            continue;
        }
        const float3 dir = (float3)(xs[lane], ys[lane], zs[lane]);
        const __global float4* tri = tris + 3 * slots[lane];
        const float3 n = facing_normal(tri[0].xyz, tri[1].xyz, tri[2].xyz, dir);
        const float3 ao_org = offset_origin(org, dir, ts[lane], n, eps_floor);
        int open = 0;
        for (int base = 0; base < spp; base += PACKET) {
            // Unused lanes (the last packet of an spp that is no multiple of PACKET) trace
            // the normal, masked off.
            float ax[PACKET], ay[PACKET], az[PACKET];
            const int count = min(PACKET, spp - base);
            for (int k = 0; k < PACKET; ++k) {
                float3 d = n;
                if (k < count) {
                    uint state = sample_state(pixel, (uint)(base + k), seed);
                    d = cosine_direction(n, &state);
                }
                ax[k] = d.x;
                ay[k] = d.y;
                az[k] = d.z;
            }
            const Packet pk = make_packet(vload8(0, ax), vload8(0, ay), vload8(0, az));
            const int8 active = (int8)(0, 1, 2, 3, 4, 5, 6, 7) < (int8)(count);
            const int8 blocked = packet_occluded(nodes, leaves, tris, ao_org, &pk, radius, active);
            const int4 b4 = blocked.lo + blocked.hi;
            const int2 b2 = b4.lo + b4.hi;
            open += count + (b2.x + b2.y);  // blocked lanes are -1
        }
        image[pixel] = (float)open / (float)spp;
        hits[pixel] = 1;
    }
}

// A packet of `count` <= PACKET of the host's rays, from ray `first` on, sharing its origin
// and tmax; see `trace`.
inline void trace_packet(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                         const __global float4* rays, __global float* t_out, __global int* id_out, int first,
                         int count, bool any_hit) {
    // Unused lanes repeat the first ray, masked off.
    float xs[PACKET], ys[PACKET], zs[PACKET];
    for (int lane = 0; lane < PACKET; ++lane) {
        const float4 d = rays[2 * (first + (lane < count ? lane : 0)) + 1];
        xs[lane] = d.x;
        ys[lane] = d.y;
        zs[lane] = d.z;
    }
    const Packet p = make_packet(vload8(0, xs), vload8(0, ys), vload8(0, zs));
    const float3 org = rays[2 * first].xyz;
    const float tmax = rays[2 * first + 1].w;
    const int8 active = (int8)(0, 1, 2, 3, 4, 5, 6, 7) < (int8)(count);
    float ts[PACKET];
    int slots[PACKET];
    if (any_hit) {
        vstore8(packet_occluded(nodes, leaves, tris, org, &p, tmax, active), 0, slots);
        for (int lane = 0; lane < count; ++lane) {
            id_out[first + lane] = slots[lane] ? 0 : -1;
            t_out[first + lane] = 0.0f;
        }
        return;
    }
    float8 t8;
    int8 slot8;
    packet_closest(nodes, leaves, tris, org, &p, tmax, active, &t8, &slot8);
    vstore8(t8, 0, ts);
    vstore8(slot8, 0, slots);
    for (int lane = 0; lane < count; ++lane) {
        const int s = slots[lane];
        id_out[first + lane] = s < 0 ? -1 : as_int(tris[3 * s].w);
        t_out[first + lane] = s < 0 ? 0.0f : ts[lane];
    }
}

// The host's rays, for tests: rays[2 i] = (org, 0), rays[2 i + 1] = (dir, tmax), PACKET
// consecutive rays to a work-item. When they share the first one's origin and tmax bit for
// bit they are traced as one packet, as `ao` traces a block's primary rays or a pixel's AO
// rays; otherwise each is a packet with one live lane. Writes the closest hit's distance and
// triangle id (-1: none), or with any_hit set only whether the ray is blocked (id 0 or -1).
__kernel void trace(const __global float* nodes, const __global uint2* leaves, const __global float4* tris,
                    const __global float4* rays, __global float* t_out, __global int* id_out, int count,
                    int any_hit) {
    const int first = (int)get_global_id(0) * PACKET;
    if (first >= count) return;
    const int n = min(PACKET, count - first);
    bool shared = true;
    for (int k = 1; k < n; ++k)
        shared = shared && all(as_int4(rays[2 * (first + k)]) == as_int4(rays[2 * first])) &&
                 as_int(rays[2 * (first + k) + 1].w) == as_int(rays[2 * first + 1].w);
    if (shared) {
        trace_packet(nodes, leaves, tris, rays, t_out, id_out, first, n, any_hit != 0);
        return;
    }
    for (int k = 0; k < n; ++k) trace_packet(nodes, leaves, tris, rays, t_out, id_out, first + k, 1, any_hit != 0);
}
