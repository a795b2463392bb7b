// Fuzz target: fitting a scene into the renderer's single precision (render/framing.h) and
// rendering it on the CPU reference, for any soup the builder takes (fuzz_input.h). Only a
// scene with nothing to frame (no finite triangle, or all of them at one point) may be refused,
// with std::runtime_error; any other renders an image whose every pixel is a fraction in
// [0, 1]. Anything else aborts.
#include "fuzz_input.h"

#include "render/cpu_reference.h"
#include "render/framing.h"
#include "render/gpu_bvh.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const fuzz::SoupInput in = fuzz::soup_from_bytes(data, size, 500);
    const sbvh::Tree tree = sbvh::build(in.soup, in.params);
    const rt::Framing framing = rt::frame_scene(rt::scene_bounds(in.soup));
    const rt::GpuBvh bvh = rt::make_gpu_bvh(tree, in.soup, framing.scale_exp);
    try {
        const rt::AoParams p = rt::framed_ao_params(framing, 6, 4, 4, 0.0, "fuzz-scene");
        rt::validate(p);
        const rt::CameraRays rays = rt::camera_rays(rt::framed_camera(framing, 1.5f, "fuzz-scene"), 6, 4);
        const rt::AoImage image = rt::render_cpu(bvh, rays, p, 1);
        for (float v : image.pixels)
            if (!(v >= 0.0f && v <= 1.0f)) {
                std::fprintf(stderr, "fuzz_framing: a pixel of %g (scale 2^%d, diagonal %g)\n", double(v),
                             framing.scale_exp, framing.diagonal);
                std::abort();
            }
    } catch (const std::runtime_error& e) {
        if (framing.diagonal > 0.0) {
            std::fprintf(stderr, "fuzz_framing: a scene of diagonal %g refused: %s\n", framing.diagonal, e.what());
            std::abort();
        }
    }
    return 0;
}
