// sbvh verify: build a scene's tree (or read a dump) and run the independent checks of
// sbvh::verify_tree on it.
#include "app/build_command.h"
#include "app/build_options.h"
#include "app/commands.h"
#include "app/dump.h"
#include "app/report.h"
#include "app/runtime.h"
#include "core/verify.h"
#include "scene/scene.h"
#include "util/atomic_file.h"

#include <cstdio>
#include <memory>
#include <stdexcept>

namespace app {
namespace {

struct VerifyCommand {
    std::string scene_path, dump_path, json_path;
    int rays = sbvh::VerifyOptions{}.rays;
    int samples = sbvh::VerifyOptions{}.samples_per_triangle;
    uint64_t seed = sbvh::VerifyOptions{}.seed;
    sbvh::BuildParams params;
};

void run_verify(const VerifyCommand& c) {
    if (c.scene_path.empty() == c.dump_path.empty())
        throw std::runtime_error("verify: give either a scene or --dump FILE");

    sbvh::TriangleSoup triangles;
    sbvh::Tree tree;
    std::string source;
    if (!c.dump_path.empty()) {
        Dump d = read_dump(c.dump_path);
        triangles = std::move(d.triangles);
        tree = std::move(d.tree);
        source = c.dump_path;
    } else {
        scene::Scene scene = scene::load_gltf(c.scene_path);
        configure_runtime(c.params.threads);
        tree = sbvh::build(scene.triangles, c.params);
        triangles = std::move(scene.triangles);
        source = scene.name;
    }

    sbvh::VerifyOptions opt;
    opt.seed = c.seed;
    opt.rays = c.rays;
    opt.samples_per_triangle = c.samples;
    // A dump does not record the costs it was built with; the options (defaults 1, 1) say
    // which SAH to report.
    opt.traversal_cost = c.params.traversal_cost;
    opt.intersection_cost = c.params.intersection_cost;
    const sbvh::VerifyReport r = sbvh::verify_tree(triangles, tree, opt);

    if (!c.json_path.empty()) {
        nlohmann::json j;
        j["ok"] = r.ok;
        j["errors"] = r.errors;
        j["error_count"] = r.error_count;
        j[c.dump_path.empty() ? "scene" : "dump"] = c.dump_path.empty() ? c.scene_path : c.dump_path;
        j["variant"] = variant_name();
        if (c.dump_path.empty()) j["params"] = params_json(c.params, sbvh::builder_tunables());
        j["seed"] = c.seed;
        j["triangles"] = r.triangles;
        j["skipped_triangles"] = r.skipped_triangles;
        j["nodes"] = r.nodes;
        j["leaves"] = r.leaves;
        j["references"] = r.references;
        j["depth"] = r.depth;
        j["sah"] = r.sah;
        j["tree_sah"] = r.tree_sah;
        j["rays_checked"] = r.rays_checked;
        j["rays_hit"] = r.rays_hit;
        j["hits_off_triangle"] = r.hits_off_triangle;
        j["points_checked"] = r.points_checked;
        util::write_file_atomically(c.json_path, j.dump(2) + "\n");
    }
    std::printf("%s: %s\n", source.c_str(), sbvh::format_summary(r).c_str());
    if (!r.ok) throw std::runtime_error("verification failed: " + std::to_string(r.error_count) + " errors");
}

}  // namespace

void add_verify_command(CLI::App& app) {
    auto c = std::make_shared<VerifyCommand>();
    CLI::App* cmd = app.add_subcommand("verify", "Check a built tree independently of the builder");
    CLI::Option* scene = cmd->add_option("scene", c->scene_path, "Scene file (.glb or .gltf) to build and check")
                             ->check(CLI::ExistingFile);
    cmd->add_option("--dump", c->dump_path, "Check this tree dump instead (docs/tree-format.md)")
        ->check(CLI::ExistingFile)
        ->excludes(scene);
    cmd->add_option("--rays", c->rays, "Random rays compared against brute force")
        ->check(CLI::Range(0, 100000000))
        ->capture_default_str();
    cmd->add_option("--samples", c->samples, "Random points per triangle for the coverage check")
        ->check(CLI::Range(0, 1000000))
        ->capture_default_str();
    cmd->add_option("--seed", c->seed, "Seed of the random rays and points")->capture_default_str();
    cmd->add_option("--json", c->json_path, "Write the report as JSON");
    add_build_options(cmd, c->params, sbvh::builder_tunables());
    cmd->callback([c] { run_verify(*c); });
}

}  // namespace app
