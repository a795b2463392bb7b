// sbvh render: load a scene, build its tree with this binary's variant, render ambient
// occlusion with OpenCL (or the CPU reference) and report the timings; --convergence
// measures the error of low sample counts against a cached high-count reference.
//
// run_render reads as the job's steps: validate the arguments (before any work), build the
// tree (and relay it out when asked), fit the scene into single precision and pick the
// camera (render/framing.h, render_camera.h), time the renders or run the convergence ladder
// (render_timing.h), then replay the rays through cache models when asked (locality/).
#include "app/cmd_render.h"

#include "app/build_command.h"
#include "app/build_options.h"
#include "app/commands.h"
#include "app/memory_check.h"
#include "app/render_camera.h"
#include "app/render_locality.h"
#include "app/render_timing.h"
#include "app/report.h"
#include "app/runtime.h"
#include "locality/relayout.h"
#include "locality/replay.h"
#include "render/ao_types.h"
#include "render/camera.h"
#include "render/framing.h"
#include "render/gpu_bvh.h"
#include "render/image_io.h"
#include "render/opencl_renderer.h"
#include "scene/scene.h"
#include "util/atomic_file.h"
#include "util/memory.h"
#include "util/stopwatch.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace app {
namespace {

struct RenderCommand {
    std::string scene_path, size = "512x512", out_path, json_path, camera, manifest;
    std::string cache_dir = "build/render-cache", local_size = "8x8", relayout = "none", memory_limit = "auto";
    std::vector<std::string> cache_configs;  // empty: locality::default_cache_configs()
    int spp = 16, reps = 5, device = 0, cpu_threads = 0, ref_spp = 1024;
    int ladder_max_spp = 0;  // 0: ref_spp / kReferenceToLadder
    float radius = 0.0f;  // 0: not given, 0.1 x the scene's diagonal
    float background = 1.0f;
    uint32_t seed = 0;
    bool cpu = false, convergence = false, quiet = false, locality = false;
    sbvh::BuildParams params;
};

// What the arguments alone decide, checked before any work is done.
struct RenderSettings {
    int width = 0, height = 0, local_x = 0, local_y = 0;
    std::optional<rt::Camera> camera;  // nullopt: framed automatically
    std::string camera_source = "auto";
    std::vector<locality::CacheConfig> caches;
};

void check_output_folder(const std::string& path, const char* what) {
    if (path.empty()) return;
    const std::filesystem::path dir = std::filesystem::path(path).parent_path();
    if (!dir.empty() && !std::filesystem::is_directory(dir))
        throw std::runtime_error(std::string(what) + " folder " + dir.string() + " does not exist");
}

RenderSettings validate(const RenderCommand& c) {
    RenderSettings s;
    parse_image_size(c.size, s.width, s.height);
    parse_image_size(c.local_size, s.local_x, s.local_y);
    if (c.spp < 1) throw std::runtime_error("render: --spp must be at least 1");
    if (c.reps < 1) throw std::runtime_error("render: --reps must be at least 1");
    if (c.radius < 0.0f || !std::isfinite(c.radius)) throw std::runtime_error("render: --radius must be positive");
    if (!c.out_path.empty() && !rt::is_supported_image_path(c.out_path))
        throw std::runtime_error("render: --out " + c.out_path + ": the extension must be .exr or .png");
    // The portable flavour says so before any work, not after the renders.
    if (!c.out_path.empty() && !rt::image_files_available())
        throw std::runtime_error("render: " + rt::image_files_unavailable() + ": --out " + c.out_path +
                                 " cannot be written");
    if (c.convergence && !rt::image_files_available())
        throw std::runtime_error("render: " + rt::image_files_unavailable() + ": --convergence keeps its reference "
                                 "as an image file in --cache-dir");
    check_output_folder(c.out_path, "--out");
    check_output_folder(c.json_path, "--json");
    s.camera = chosen_camera(c.camera, c.manifest, c.scene_path, s.camera_source);
    if (c.convergence && c.ref_spp < kReferenceToLadder)
        throw std::runtime_error("render: --ref-spp " + std::to_string(c.ref_spp) + " must be at least " +
                                 std::to_string(kReferenceToLadder) + " (" + std::to_string(kReferenceToLadder) +
                                 " x the ladder's largest spp, which is at least 1)");
    if (c.ladder_max_spp > c.ref_spp / kReferenceToLadder)
        throw std::runtime_error("render: --ladder-max-spp " + std::to_string(c.ladder_max_spp) + " is above --ref-spp / " +
                                 std::to_string(kReferenceToLadder) + " = " + std::to_string(c.ref_spp / kReferenceToLadder) +
                                 ": the reference's own noise would dominate the errors measured against it");
    if (!c.locality && !c.cache_configs.empty()) throw std::runtime_error("render: --cache-config needs --locality");
    for (const std::string& spec : c.cache_configs) {
        try {
            s.caches.push_back(locality::parse_cache_config(spec));
        } catch (const std::invalid_argument& e) {
            throw std::runtime_error(std::string("render: --cache-config: ") + e.what());
        }
        for (size_t i = 0; i + 1 < s.caches.size(); ++i)
            if (s.caches[i].name == s.caches.back().name)
                throw std::runtime_error("render: --cache-config: the name '" + s.caches.back().name + "' is used twice");
    }
    if (c.locality && s.caches.empty()) s.caches = locality::default_cache_configs();
    rt::AoParams probe;  // size and spp against the renderer's own limits
    probe.width = s.width;
    probe.height = s.height;
    probe.spp = c.convergence ? std::max(c.spp, c.ref_spp) : c.spp;
    rt::validate(probe);
    return s;
}

// The renderer's identity: which device (or the CPU reference) and how it was timed.
void describe_renderer(const AoRenderer& renderer, const RenderCommand& c, const RenderSettings& s, nlohmann::json& j) {
    if (renderer.cl) {
        const rt::ClDeviceInfo& d = renderer.cl->device();
        j["renderer"] = "opencl";
        j["device_index"] = d.index;
        j["platform"] = d.platform;
        j["platform_version"] = d.platform_version;
        j["device"] = d.device;
        j["device_version"] = d.device_version;
        j["device_type"] = d.type;
        j["driver"] = d.driver;
        j["compute_units"] = d.compute_units;
        j["kernel_file"] = renderer.cl->kernel_path();
        j["local_size"] = {s.local_x, s.local_y};
        j["timing"] = "kernel_ms from OpenCL profiling events, wall_ms enqueue to read-back";
    } else {
        j["renderer"] = "cpu";
        j["cpu_threads"] = c.cpu_threads;
        j["timing"] = "host clock (kernel_ms equals wall_ms)";
    }
}

void run_render(const RenderCommand& c) {
    const RenderSettings settings = validate(c);
    const int width = settings.width, height = settings.height;

    AoRenderer renderer;
    renderer.cpu_threads = c.cpu_threads;
    if (!c.cpu) {
        renderer.cl = std::make_unique<rt::OpenClRenderer>(c.device);
        renderer.cl->set_local_size(settings.local_x, settings.local_y);
    }

    const MemoryLimit limit = resolve_memory_limit(c.memory_limit);
    const BuildBytes build_bytes = [&c](uint64_t n) { return sbvh::build_memory_bytes(n, c.params); };
    const util::Stopwatch load_clock;
    const scene::Scene scene = load_within(c.scene_path, limit, build_bytes);
    const double load_ms = load_clock.ms();
    const uint64_t resident_before_build = util::resident_bytes();
    configure_runtime(c.params.threads);
    sbvh::BuildStats stats;
    const util::Stopwatch build_clock;
    const sbvh::Tree built = sbvh::build(scene.triangles, c.params, &stats);
    const double build_ms = build_clock.ms();
    sbvh::measure_tree(built, c.params, stats);
    // The renderer sees the builder's own node order unless --relayout asks for another.
    std::optional<sbvh::Tree> relaid;
    double relayout_ms = 0.0;
    if (c.relayout == "dfs") {
        const util::Stopwatch relayout_clock;
        relaid = locality::relayout_depth_first(built);
        relayout_ms = relayout_clock.ms();
    }
    const sbvh::Tree& tree = relaid ? *relaid : built;

    const rt::Framing framing = rt::frame_scene(rt::scene_bounds(scene.triangles));
    const rt::GpuBvh bvh = rt::make_gpu_bvh(tree, scene.triangles, framing.scale_exp);
    renderer.bvh = &bvh;
    if (renderer.cl) renderer.cl->upload(bvh);

    rt::AoParams p = rt::framed_ao_params(framing, width, height, c.spp, double(c.radius), c.scene_path);
    p.seed = c.seed;
    p.background = c.background;
    rt::validate(p);
    const rt::Camera cam = settings.camera ? rt::scaled_camera(*settings.camera, framing)
                                           : rt::framed_camera(framing, float(width) / float(height), c.scene_path);
    const rt::CameraRays rays = rt::camera_rays(cam, width, height);

    if (!c.quiet) {
        std::printf("%s: %zu triangles, %s, tree %zu nodes depth %u, built in %.1f ms\n", scene.name.c_str(),
                    scene.triangles.size(), variant_name().c_str(), bvh.nodes.size(), bvh.depth, build_ms);
        if (renderer.cl) {
            const rt::ClDeviceInfo& d = renderer.cl->device();
            std::printf("  device %d: %s / %s, driver %s\n", d.index, d.platform.c_str(), d.device.c_str(),
                        d.driver.c_str());
        } else {
            std::printf("  CPU reference renderer\n");
        }
    }

    nlohmann::json j;
    j["scene"] = c.scene_path;
    j["scene_name"] = scene.name;
    j["triangles"] = scene.triangles.size();
    j["variant"] = variant_name();
    j["compiler"] = compiler_description();
    j["runtime"] = runtime_description();
    j["load_ms"] = load_ms;
    j["build_ms"] = build_ms;
    j["build"] = stats_json(stats);
    j["params"] = params_json(c.params, sbvh::builder_tunables());
    j["threads"] = c.params.threads;
    add_tree_fields(j, tree_hashes(built), nullptr);  // as built, whatever --relayout says
    j["relayout"] = {{"kind", c.relayout}};
    if (relaid) {
        j["relayout"]["ms"] = relayout_ms;
        add_tree_fields(j["relayout"], tree_hashes(tree), nullptr);
    }
    j["gpu_tree"] = {{"nodes", bvh.nodes.size()}, {"leaves", bvh.leaves.size()},
                     {"triangles", bvh.triangles.size()}, {"depth", bvh.depth}};
    describe_renderer(renderer, c, settings, j);
    j["width"] = width;
    j["height"] = height;
    j["radius"] = std::ldexp(double(p.radius), -framing.scale_exp);  // scene units
    j["render_scale_exp"] = framing.scale_exp;  // the renderer works on the scene x 2^this (render/framing.h)
    j["scene_diagonal"] = framing.diagonal;
    j["seed"] = p.seed;
    j["background"] = p.background;
    j["camera"] = {{"eye", scene_point_json(cam.eye, framing.scale_exp)},
                   {"target", scene_point_json(cam.target, framing.scale_exp)},
                   {"up", {cam.up.x, cam.up.y, cam.up.z}},
                   {"vfov_deg", cam.vfov_deg},
                   {"source", settings.camera_source}};

    const int max_spp = c.ladder_max_spp > 0 ? c.ladder_max_spp : c.ref_spp / kReferenceToLadder;
    const rt::AoImage image = c.convergence ? convergence_ladder(renderer, rays, p, c.ref_spp, max_spp, c.reps,
                                                                 c.cache_dir, scene.name, scene.triangles, c.quiet, j)
                                            : time_renders(renderer, rays, p, c.reps, j);

    j["primary_hits"] = image.primary_hits;
    j["warnings"] = nlohmann::json::array();
    if (image.primary_hits == 0) {
        const std::string w = "no primary ray hit the scene: the image is the background only (camera " +
                              j["camera"]["eye"].dump() + " -> " + j["camera"]["target"].dump() + ")";
        std::fprintf(stderr, "sbvh render: warning: %s: %s\n", c.scene_path.c_str(), w.c_str());
        j["warnings"].push_back(w);
    }
    if (c.locality) {
        const util::Stopwatch locality_clock;
        const locality::LocalityReport report =
            locality::replay_locality(bvh, rays, p, settings.local_x, settings.local_y, settings.caches);
        j["locality"] = locality_json(report);
        j["locality"]["ms"] = locality_clock.ms();
    }

    if (!c.out_path.empty()) {
        rt::write_image(c.out_path, width, height, image.pixels);
        j["image"] = c.out_path;
    }
    j["memory"] = memory_json(limit, scene.triangles.size(), build_bytes, resident_before_build);
    if (!c.json_path.empty()) util::write_file_atomically(c.json_path, j.dump(2) + "\n");
    if (!c.quiet && !c.convergence)
        std::printf("  %dx%d, %d spp, radius %g: %llu rays, kernel %.2f ms, wall %.2f ms (median of %d), "
                    "%.2f M rays/s\n",
                    width, height, c.spp, double(p.radius), (unsigned long long)j["rays"].get<uint64_t>(),
                    j["kernel_ms_median"].get<double>(), j["wall_ms_median"].get<double>(), c.reps,
                    j["rays_per_second"].get<double>() * 1e-6);
}

}  // namespace

void add_render_command(CLI::App& app) {
    auto c = std::make_shared<RenderCommand>();
    CLI::App* cmd = app.add_subcommand("render", "Render ambient occlusion with the tree this variant builds");
    cmd->add_option("scene", c->scene_path, "Scene file (.glb or .gltf)")->required()->check(CLI::ExistingFile);
    cmd->add_option("--spp", c->spp, "AO rays per pixel")->check(CLI::Range(1, 1 << 20))->capture_default_str();
    cmd->add_option("--size", c->size, "Image size WxH")->capture_default_str();
    cmd->add_option("--radius", c->radius, "AO ray length (default: 0.1 x the scene's bounding-box diagonal)")
        ->check(CLI::Validator(
            [](std::string& v) -> std::string {
                char* end = nullptr;
                const double r = std::strtod(v.c_str(), &end);
                return end != v.c_str() && *end == '\0' && std::isfinite(r) && r > 0 ? "" : "must be a positive number";
            },
            "POSITIVE"));
    cmd->add_option("--reps", c->reps, "Timed repetitions after one warm-up run")
        ->check(CLI::Range(1, 100000))->capture_default_str();
    cmd->add_option("--out", c->out_path, "Image file (.exr float or .png 8-bit)");
    cmd->add_option("--json", c->json_path, "Report file");
    cmd->add_option("--device", c->device, "OpenCL device, flat index over all platforms")
        ->check(CLI::NonNegativeNumber)->capture_default_str();
    cmd->add_flag("--cpu", c->cpu, "Render with the C++ reference instead of OpenCL");
    cmd->add_option("--cpu-threads", c->cpu_threads, "Threads of the CPU reference (0: all cores)")
        ->check(CLI::Range(0, 4096));
    cmd->add_option("--background", c->background, "Value of pixels whose primary ray misses")
        ->check(CLI::Range(-1e30, 1e30))->capture_default_str();
    cmd->add_option("--seed", c->seed, "Random stream of the AO samples")->capture_default_str();
    cmd->add_option("--camera", c->camera, "eye_x,eye_y,eye_z,target_x,target_y,target_z,vfov_deg (up is +y)");
    cmd->add_option("--manifest", c->manifest, "Scene manifest to take the camera from, by file name")
        ->check(CLI::ExistingFile);
    cmd->add_flag("--convergence", c->convergence, "Error of spp 1, 2, 4, ... against a high-spp reference");
    cmd->add_option("--ref-spp", c->ref_spp, "Samples per pixel of the convergence reference")
        ->check(CLI::Range(1, 1 << 20))->capture_default_str();
    cmd->add_option("--ladder-max-spp", c->ladder_max_spp,
                    "Largest spp of the convergence ladder (default and maximum: --ref-spp / 16)")
        ->check(CLI::Range(1, 1 << 20));
    cmd->add_option("--cache-dir", c->cache_dir, "Where convergence references are cached")->capture_default_str();
    cmd->add_option("--local-size", c->local_size, "OpenCL work-group size WxH")->capture_default_str();
    cmd->add_option("--relayout", c->relayout,
                    "Node order the renderer sees: none (the builder's own) or dfs (depth-first renumbering)")
        ->check(CLI::IsMember({"none", "dfs"}))->capture_default_str();
    cmd->add_flag("--locality", c->locality,
                  "Replay the render's rays through cache models and report node fetches, misses and layout measures");
    cmd->add_option("--cache-config", c->cache_configs,
                    "NAME:LINE:L1:L1WAYS:L2:L2WAYS[:UNITS] for --locality, repeatable "
                    "(default gpu:128:128K:8:3M:16:16 and cpu:64:32K:8:1M:16:1)");
    cmd->add_flag("--quiet", c->quiet, "No summary on stdout");
    add_build_options(cmd, c->params, sbvh::builder_tunables());
    add_memory_option(cmd, c->memory_limit);
    cmd->callback([c] { run_render(*c); });
}

}  // namespace app
