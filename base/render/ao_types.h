// What one ambient-occlusion render takes and gives, shared by the OpenCL renderer and the
// CPU reference.
#pragma once

#include "render/camera.h"
#include "render/kernels/ao_common.h"
#include "core/bounds.h"

#include <cstdint>
#include <functional>
#include <vector>

namespace rt {

// The kernel's unit of work (kernels/ao_common.h): one work-item renders a 4 x 2 block of
// pixels, tracing their primary rays as one packet of 8 and then each hit pixel's AO rays in
// packets of 8.
constexpr int kBlockWidth = AO_BLOCK_W, kBlockHeight = AO_BLOCK_H, kPacketRays = AO_PACKET;

struct AoParams {
    int width = 64, height = 64;
    int spp = 16;              // AO rays per pixel whose primary ray hits
    float radius = 1.0f;       // AO rays' maximum distance
    uint32_t seed = 0;         // random stream; the same seed gives the same image
    float background = 1.0f;   // value of pixels whose primary ray misses
    float eps_floor = 0.0f;    // smallest AO origin offset (see offset_origin)
};

// Throws std::runtime_error naming the offending value: size not positive or above
// 16384 x 16384, spp outside [1, 1 << 20], radius not finite and positive, eps_floor
// negative.
void validate(const AoParams& p);

struct AoImage {
    int width = 0, height = 0;
    std::vector<float> pixels;     // row-major, row 0 at the top; fraction of unoccluded rays
    uint64_t primary_hits = 0;     // pixels whose primary ray hit a triangle
    uint64_t rays = 0;             // rays traced: one per pixel plus spp per hit pixel
};

// The image loop of every CPU AO tracer (the reference, Embree's): rows handed out one at a
// time to `threads` threads (0: every core). open_rays(x, y, pixel) traces one pixel: how
// many of its spp AO rays are unoccluded, or -1 when its primary ray hits nothing (the pixel
// keeps the background). Fills the pixels, primary hits and ray count.
AoImage render_rows(const AoParams& p, int threads, const std::function<int(int x, int y, uint32_t pixel)>& open_rays);

}  // namespace rt
