// sbvh-embree ao: Embree's CPU ambient occlusion on the rays `sbvh render` traces (same
// framing, camera, AO radius, offsets and sample streams; render/ao_math.h), timed like the
// renderer's CPU reference (app/render_timing.h: one warm-up render, then --reps; the host
// clock), with the report's timing, ray and image fields under the names sbvh render uses.
// The scene's BVH is Embree's own (rtcCommitScene, high quality), built once before the renders.
#include "app/commands.h"
#include "app/render_camera.h"
#include "app/render_timing.h"
#include "render/ao_types.h"
#include "render/camera.h"
#include "render/framing.h"
#include "render/gpu_bvh.h"
#include "scene/scene.h"
#include "tools/embree/ao.h"
#include "tools/embree/commands.h"
#include "tools/embree/device.h"
#include "util/atomic_file.h"
#include "util/stopwatch.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>

namespace embree_tool {
namespace {

struct AoCommand {
    std::string scene_path, size = "512x512", json_path, camera, manifest;
    int spp = 16, reps = 5, threads = 1;
    float radius = 0.0f;  // 0: 0.1 x the scene's diagonal, as sbvh render
    float background = 1.0f;
    uint32_t seed = 0;
    bool quiet = false;
};

void run_ao(const AoCommand& c) {
    // What the arguments alone decide, before any work.
    int width = 0, height = 0;
    app::parse_image_size(c.size, width, height);
    if (!c.json_path.empty()) {
        const std::filesystem::path dir = std::filesystem::path(c.json_path).parent_path();
        if (!dir.empty() && !std::filesystem::is_directory(dir))
            throw std::runtime_error("--json folder " + dir.string() + " does not exist");
    }
    std::string camera_source = "auto";
    const std::optional<rt::Camera> given = app::chosen_camera(c.camera, c.manifest, c.scene_path, camera_source);

    const util::Stopwatch load_clock;
    const scene::Scene scene = scene::load_gltf(c.scene_path);
    const double load_ms = load_clock.ms();
    const int threads_before = process_threads();
    const Device device(c.threads);

    const rt::Framing framing = rt::frame_scene(rt::scene_bounds(scene.triangles));
    rt::AoParams p = rt::framed_ao_params(framing, width, height, c.spp, double(c.radius), c.scene_path);
    p.seed = c.seed;
    p.background = c.background;
    rt::validate(p);
    const rt::Camera cam = given ? rt::scaled_camera(*given, framing)
                                 : rt::framed_camera(framing, float(width) / float(height), c.scene_path);
    const rt::CameraRays rays = rt::camera_rays(cam, width, height);

    const AoScene embree_scene(device, scene.triangles, framing.scale_exp);
    app::AoRenderer renderer;
    renderer.host = [&](const rt::CameraRays& r, const rt::AoParams& q) { return embree_scene.render(r, q, c.threads); };
    if (!c.quiet)
        std::printf("%s: %zu triangles (%llu skipped), Embree %s scene committed in %.1f ms, %d thread(s)\n",
                    scene.name.c_str(), scene.triangles.size(), (unsigned long long)embree_scene.skipped(),
                    RTC_VERSION_STRING, embree_scene.commit_ms(), c.threads);

    nlohmann::json j;
    j["scene"] = c.scene_path;
    j["scene_name"] = scene.name;
    j["triangles"] = scene.triangles.size();
    j["skipped_triangles"] = embree_scene.skipped();
    j["variant"] = "Embree";
    j["compiler"] = app::compiler_description();
    j["runtime"] = device.describe();
    j["load_ms"] = load_ms;
    j["build_ms"] = embree_scene.commit_ms();  // rtcCommitScene: Embree's own BVH for tracing
    j["threads"] = c.threads;
    j["renderer"] = "embree";
    j["traversal"] = "rtcIntersect1 (primary) and rtcOccluded1 (AO), one ray per call, RTC_BUILD_QUALITY_HIGH scene";
    j["timing"] = "host clock (kernel_ms equals wall_ms)";
    j["width"] = width;
    j["height"] = height;
    j["radius"] = std::ldexp(double(p.radius), -framing.scale_exp);  // scene units
    j["render_scale_exp"] = framing.scale_exp;
    j["scene_diagonal"] = framing.diagonal;
    j["seed"] = p.seed;
    j["background"] = p.background;
    j["camera"] = {{"eye", app::scene_point_json(cam.eye, framing.scale_exp)},
                   {"target", app::scene_point_json(cam.target, framing.scale_exp)},
                   {"up", {cam.up.x, cam.up.y, cam.up.z}},
                   {"vfov_deg", cam.vfov_deg},
                   {"source", camera_source}};

    const rt::AoImage image = app::time_renders(renderer, rays, p, c.reps, j);
    // TBB workers for rtcCommitScene; the render threads have ended by now.
    j["embree_threads_started"] = process_threads() - threads_before;
    j["warnings"] = nlohmann::json::array();
    if (image.primary_hits == 0) {
        const std::string w = "no primary ray hit the scene: the image is the background only";
        std::fprintf(stderr, "sbvh-embree ao: warning: %s: %s\n", c.scene_path.c_str(), w.c_str());
        j["warnings"].push_back(w);
    }
    if (!c.json_path.empty()) util::write_file_atomically(c.json_path, j.dump(2) + "\n");
    if (!c.quiet)
        std::printf("  %dx%d, %d spp, radius %g: %llu rays, wall %.2f ms (median of %d), %.2f M rays/s, mean AO %.6f\n",
                    width, height, c.spp, double(p.radius), (unsigned long long)image.rays,
                    j["wall_ms_median"].get<double>(), c.reps, j["rays_per_second"].get<double>() * 1e-6,
                    j["mean_value"].get<double>());
}

}  // namespace

void add_ao_command(CLI::App& app) {
    auto c = std::make_shared<AoCommand>();
    CLI::App* cmd = app.add_subcommand("ao", "Embree's CPU ambient occlusion on the rays sbvh render traces");
    cmd->add_option("scene", c->scene_path, "Scene file (.glb or .gltf)")->required()->check(CLI::ExistingFile);
    cmd->add_option("--spp", c->spp, "AO rays per pixel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
    cmd->add_option("--size", c->size, "Image size WxH")->capture_default_str();
    cmd->add_option("--radius", c->radius, "AO ray length (default: 0.1 x the scene's bounding-box diagonal)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--reps", c->reps, "Timed repetitions after one warm-up run")
        ->check(CLI::Range(1, 100000))->capture_default_str();
    cmd->add_option("--threads", c->threads, "Threads tracing rays, and the Embree device's threads")
        ->check(CLI::Range(1, 4096))->capture_default_str();
    cmd->add_option("--json", c->json_path, "Report file");
    cmd->add_option("--background", c->background, "Value of pixels whose primary ray misses")
        ->check(CLI::Range(-1e30, 1e30))->capture_default_str();
    cmd->add_option("--seed", c->seed, "Random stream of the AO samples")->capture_default_str();
    cmd->add_option("--camera", c->camera, "eye_x,eye_y,eye_z,target_x,target_y,target_z,vfov_deg (up is +y)");
    cmd->add_option("--manifest", c->manifest, "Scene manifest to take the camera from, by file name")
        ->check(CLI::ExistingFile);
    cmd->add_flag("--quiet", c->quiet, "No summary on stdout");
    cmd->callback([c] { run_ao(*c); });
}

}  // namespace embree_tool
