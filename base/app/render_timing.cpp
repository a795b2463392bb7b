#include "app/render_timing.h"

#include "app/report.h"
#include "render/cpu_reference.h"
#include "render/image_io.h"
#include "util/hash.h"
#include "util/resource_usage.h"
#include "util/stopwatch.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <vector>

namespace app {
namespace {

// Names a cached reference by everything its pixels depend on; bump kRenderVersion whenever
// the kernel's maths changes so that stale references are not reused.
std::string reference_key(const sbvh::TriangleSoup& soup, const rt::CameraRays& cam, const rt::AoParams& p) {
    constexpr uint32_t kRenderVersion = 1;
    util::Fnv1a h;
    h.add(&kRenderVersion, sizeof(kRenderVersion));
    h.add(soup.data(), soup.size() * sizeof(sbvh::Triangle));
    h.add(&cam, sizeof(cam));
    const float floats[3] = {p.radius, p.background, p.eps_floor};
    const int32_t ints[3] = {p.width, p.height, p.spp};
    h.add(floats, sizeof(floats));
    h.add(ints, sizeof(ints));
    h.add(&p.seed, sizeof(p.seed));
    return util::hex64(h.value());
}

// FNV-1a over the pixels' bits: equal hashes mean bitwise equal images (the files' bytes may
// differ by metadata such as time stamps).
uint64_t image_hash(const std::vector<float>& pixels) {
    util::Fnv1a h;
    for (float v : pixels) {
        uint32_t bits;
        std::memcpy(&bits, &v, sizeof bits);
        h.add_u32_le(bits);
    }
    return h.value();
}

}  // namespace

rt::AoImage AoRenderer::render(const rt::CameraRays& camera, const rt::AoParams& params, double& kernel_ms,
                               double& wall_ms) {
    if (cl) {
        rt::ClTiming t;
        rt::AoImage img = cl->render(camera, params, &t);
        kernel_ms = t.kernel_ms;
        wall_ms = t.wall_ms;
        return img;
    }
    const util::Stopwatch clock;
    rt::AoImage img = host ? host(camera, params) : rt::render_cpu(*bvh, camera, params, cpu_threads);
    wall_ms = kernel_ms = clock.ms();
    return img;
}

rt::AoImage time_renders(AoRenderer& renderer, const rt::CameraRays& camera, const rt::AoParams& params, int reps,
                         nlohmann::json& out) {
    double k = 0, w = 0;
    nlohmann::json usage = nlohmann::json::array();
    util::UsageSnapshot before = util::usage_now();
    const rt::AoImage first = renderer.render(camera, params, k, w);
    usage.push_back(usage_json(util::usage_between(before, util::usage_now()), true));
    out["warmup_kernel_ms"] = k;
    out["warmup_wall_ms"] = w;
    std::vector<double> kernel_ms, wall_ms;
    bool same = true;
    rt::AoImage img;
    for (int i = 0; i < reps; ++i) {
        before = util::usage_now();
        img = renderer.render(camera, params, k, w);
        usage.push_back(usage_json(util::usage_between(before, util::usage_now()), false));
        kernel_ms.push_back(k);
        wall_ms.push_back(w);
        same = same && img.pixels == first.pixels;
    }
    out["rep_usage"] = usage;  // the warm-up first
    const double km = median(kernel_ms), wm = median(wall_ms);
    out["spp"] = params.spp;
    out["reps"] = reps;
    out["kernel_ms"] = kernel_ms;
    out["wall_ms"] = wall_ms;
    out["kernel_ms_median"] = km;
    out["wall_ms_median"] = wm;
    out["rays"] = img.rays;
    out["primary_rays"] = uint64_t(params.width) * uint64_t(params.height);
    out["ao_rays"] = img.primary_hits * uint64_t(params.spp);
    out["primary_hits"] = img.primary_hits;
    out["rays_per_second"] = km > 0 ? double(img.rays) / (km * 1e-3) : 0.0;
    out["rays_per_second_wall"] = wm > 0 ? double(img.rays) / (wm * 1e-3) : 0.0;
    out["deterministic"] = same;  // every rep gave bitwise the warm-up's image
    out["image_hash"] = util::hex64(image_hash(img.pixels));
    double sum = 0;
    for (float v : img.pixels) sum += v;
    out["mean_value"] = img.pixels.empty() ? 0.0 : sum / double(img.pixels.size());
    return img;
}

rt::AoImage convergence_ladder(AoRenderer& renderer, const rt::CameraRays& camera, const rt::AoParams& params,
                               int ref_spp, int max_spp, int reps, const std::string& cache_dir,
                               const std::string& scene_name, const sbvh::TriangleSoup& triangles, bool quiet,
                               nlohmann::json& out) {
    // The reference uses its own random stream so that the ladder's error is not understated
    // by sharing samples with it.
    rt::AoParams ref = params;
    ref.spp = ref_spp;
    ref.seed = params.seed ^ 0x9e3779b9u;
    std::filesystem::create_directories(cache_dir);
    const std::string cache_file =
        (std::filesystem::path(cache_dir) / (scene_name + "-" + reference_key(triangles, camera, ref) + ".exr")).string();
    rt::AoImage reference;
    bool cached = false;
    if (std::filesystem::exists(cache_file)) {
        int w = 0, h = 0;
        std::vector<float> px = rt::read_image(cache_file, w, h);
        if (w == params.width && h == params.height) {
            reference.width = w;
            reference.height = h;
            reference.pixels = std::move(px);
            cached = true;
        }
    }
    nlohmann::json rj;
    rj["spp"] = ref.spp;
    rj["seed"] = ref.seed;
    rj["file"] = cache_file;
    rj["cached"] = cached;
    if (!cached) {
        double k = 0, w = 0;
        reference = renderer.render(camera, ref, k, w);
        rj["kernel_ms"] = k;
        rj["wall_ms"] = w;
        rj["rays"] = reference.rays;
        rt::write_image(cache_file, params.width, params.height, reference.pixels);
    }
    out["reference"] = rj;

    nlohmann::json ladder = nlohmann::json::array();
    out["ladder_max_spp"] = max_spp;
    for (int spp = 1; spp <= max_spp; spp *= 2) {
        rt::AoParams lp = params;
        lp.spp = spp;
        nlohmann::json step;
        const rt::AoImage img = time_renders(renderer, camera, lp, reps, step);
        double se = 0, max_err = 0;
        for (size_t i = 0; i < img.pixels.size(); ++i) {
            const double d = double(img.pixels[i]) - double(reference.pixels[i]);
            se += d * d;
            max_err = std::max(max_err, std::fabs(d));
        }
        step["rmse"] = std::sqrt(se / double(img.pixels.size()));
        step["max_error"] = max_err;
        if (!quiet)
            std::printf("  spp %5d: kernel %9.2f ms, wall %9.2f ms, RMSE %.5f, max error %.4f\n", spp,
                        step["kernel_ms_median"].get<double>(), step["wall_ms_median"].get<double>(),
                        step["rmse"].get<double>(), max_err);
        ladder.push_back(step);
        if (spp > max_spp / 2) break;  // also stops the doubling before it overflows
    }
    out["convergence"] = ladder;
    return reference;
}

}  // namespace app
