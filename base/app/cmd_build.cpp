// sbvh build: time the builder on one scene and report the tree it makes.
#include "app/build_options.h"
#include "app/commands.h"
#include "app/dump.h"
#include "app/report.h"
#include "app/runtime.h"
#include "core/verify.h"
#include "scene/scene.h"
#include "util/atomic_file.h"
#include "util/resource_usage.h"
#include "util/stopwatch.h"

#include <cstdio>
#include <iostream>
#include <memory>
#include <stdexcept>

namespace app {
namespace {

struct BuildCommand {
    std::string scene_path, json_path, dump_path;
    int reps = 1, warmup = 0;
    bool quiet = false, verify = false;
    sbvh::BuildParams params;
};

void run_build(const BuildCommand& c) {
    const util::Stopwatch load_clock;
    const scene::Scene scene = scene::load_gltf(c.scene_path);
    const double load_ms = load_clock.ms();
    configure_runtime(c.params.threads);

    sbvh::Tree tree;
    sbvh::BuildStats stats;
    std::vector<double> times;
    nlohmann::json usage = nlohmann::json::array();
    const int total = c.warmup + c.reps;
    for (int i = 0; i < total; ++i) {
        const util::UsageSnapshot before = util::usage_now();
        const util::Stopwatch build_clock;
        tree = sbvh::build(scene.triangles, c.params, &stats);
        const double ms = build_clock.ms();
        usage.push_back(usage_json(util::usage_between(before, util::usage_now()), i < c.warmup));
        if (i >= c.warmup) times.push_back(ms);
        if (!c.quiet && total > 1)
            print_rep_progress(i, c.warmup, total, ms);
    }
    if (!c.quiet && total > 1) std::fprintf(stderr, "\n");
    sbvh::measure_tree(tree, c.params, stats);  // after the clock: the timed part is construction alone

    sbvh::VerifyReport check;
    if (c.verify) check = sbvh::verify_tree(scene.triangles, tree, sbvh::VerifyOptions{});
    if (!c.dump_path.empty()) write_dump(c.dump_path, scene.triangles, tree);
    const TreeHashes hashes = tree_hashes(tree);
    if (!c.json_path.empty()) {
        nlohmann::json j = stats_json(stats);
        j["scene"] = c.scene_path;
        j["scene_name"] = scene.name;
        j["variant"] = variant_name();
        j["compiler"] = compiler_description();
        j["openmp_runtime"] = runtime_description();
        j["threads"] = c.params.threads;
        j["warmup"] = c.warmup;
        j["build_ms"] = times;
        j["build_ms_median"] = median(times);
        j["rep_usage"] = usage;  // warm-ups first
        j["load_ms"] = load_ms;
        j["params"] = params_json(c.params);
        add_tree_fields(j, hashes, c.verify ? &check : nullptr);
        util::write_file_atomically(c.json_path, j.dump(2) + "\n");
    }
    if (!c.quiet) {
        std::printf("%s: %llu triangles, %s, %d thread(s)\n", scene.name.c_str(),
                    (unsigned long long)stats.triangles, variant_name().c_str(), c.params.threads);
        std::printf("  build %.1f ms (median of %d), load %.1f ms\n", median(times), c.reps, load_ms);
        std::printf("  %u nodes, %u leaves, depth %u, largest leaf %u, %llu references (+%.1f%%)\n",
                    stats.shape.nodes, stats.shape.leaves, stats.shape.depth, stats.shape.largest_leaf,
                    (unsigned long long)stats.references,
                    100.0 * double(stats.slack_used) / double(std::max<uint64_t>(1, stats.triangles - stats.skipped_triangles)));
        std::printf("  %llu object splits, %llu spatial splits, %llu slack fallbacks, SAH %.4f\n",
                    (unsigned long long)stats.object_splits, (unsigned long long)stats.spatial_splits,
                    (unsigned long long)stats.slack_fallbacks, stats.sah);
        std::printf("  tree hash %s (structure), %s (node order)\n", hashes.structure.c_str(), hashes.order.c_str());
        if (c.verify) std::printf("  verify: %s\n", sbvh::format_summary(check).c_str());
    }
    if (c.verify && !check.ok) throw std::runtime_error("verification failed: " + std::to_string(check.error_count) + " errors");
}

}  // namespace

void add_build_command(CLI::App& app) {
    auto c = std::make_shared<BuildCommand>();
    CLI::App* cmd = app.add_subcommand("build", "Build the tree for a scene and report it");
    cmd->add_option("scene", c->scene_path, "Scene file (.glb or .gltf)")->required()->check(CLI::ExistingFile);
    cmd->add_option("--reps", c->reps, "Timed builds")->check(CLI::Range(1, 100000))->capture_default_str();
    cmd->add_option("--warmup", c->warmup, "Untimed builds first")->check(CLI::Range(0, 100000))->capture_default_str();
    cmd->add_option("--json", c->json_path, "Write the report as JSON");
    cmd->add_option("--dump", c->dump_path, "Write the tree (docs/tree-format.md)");
    cmd->add_flag("--quiet", c->quiet, "No summary");
    cmd->add_flag("--verify", c->verify, "Check the last tree built with the independent verifier");
    add_build_options(cmd, c->params);
    cmd->callback([c] { run_build(*c); });
}

}  // namespace app
