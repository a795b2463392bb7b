// sbvh-embree build: time rtcBuildBVH on one scene and report the tree it makes in the
// report of `sbvh build --json` (base/app/cmd_build.cpp), so that the sweep reads either.
//
// Timed per rep, as sbvh build times sbvh::build: the build primitive array made from the
// triangles (our builder makes its reference pool inside its timed call too) and rtcBuildBVH
// with our callbacks writing Embree-side nodes. Not timed: the conversion of those nodes into
// sbvh::Tree (convert_ms), which sbvh::build's time includes for its own tree, along with its
// SAH and shape statistics; a few percent of a build at most, reported so it can be added.
#include "app/commands.h"
#include "app/dump.h"
#include "app/report.h"
#include "core/verify.h"
#include "scene/scene.h"
#include "tools/embree/bvh.h"
#include "tools/embree/commands.h"
#include "tools/embree/device.h"
#include "util/atomic_file.h"
#include "util/resource_usage.h"
#include "util/stopwatch.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <stdexcept>

namespace embree_tool {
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
    const int threads_before = process_threads();  // the libraries' own, started before Embree's
    const Device device(c.params.threads);
    BvhBuilder builder(device, scene.triangles, c.params);

    sbvh::Tree tree;
    std::vector<double> times, prims_ms, convert_ms;
    nlohmann::json usage = nlohmann::json::array();
    int most_threads = 0;
    const int total = c.warmup + c.reps;
    for (int i = 0; i < total; ++i) {
        BuildTimes t;
        tree = builder.build(t);
        usage.push_back(app::usage_json(t.usage, i < c.warmup));  // the timed part's
        most_threads = std::max(most_threads, process_threads());
        if (i >= c.warmup) {
            times.push_back(t.build_ms);
            prims_ms.push_back(t.prims_ms);
            convert_ms.push_back(t.convert_ms);
        }
        if (!c.quiet && total > 1)
            app::print_rep_progress(i, c.warmup, total, t.build_ms);
    }
    if (!c.quiet && total > 1) std::fprintf(stderr, "\n");

    const sbvh::BuildStats stats = tree_stats(tree, builder, c.params);
    sbvh::VerifyReport check;
    if (c.verify) {
        sbvh::VerifyOptions options;
        options.traversal_cost = c.params.traversal_cost;
        options.intersection_cost = c.params.intersection_cost;
        check = sbvh::verify_tree(scene.triangles, tree, options);
    }
    if (!c.dump_path.empty()) app::write_dump(c.dump_path, scene.triangles, tree);
    const app::TreeHashes hashes = app::tree_hashes(tree);
    if (!c.json_path.empty()) {
        nlohmann::json j = app::stats_json(stats);
        // Embree does not say how it split each node.
        j["object_splits"] = j["spatial_splits"] = j["slack_fallbacks"] = nullptr;
        j["merged_duplicates"] = builder.merged_duplicates();
        j["scene"] = c.scene_path;
        j["scene_name"] = scene.name;
        j["variant"] = "Embree";
        j["compiler"] = app::compiler_description();
        j["openmp_runtime"] = {{"name", "none"}};  // Embree's threads are TBB's: "runtime"
        j["runtime"] = device.describe();
        // Threads the process gained from Embree's device and builds: at most threads - 1
        // (TBB workers beside this one) when "threads=N" holds.
        j["embree_threads_started"] = most_threads - threads_before;
        j["embree"] = builder.describe();
        j["threads"] = c.params.threads;
        j["warmup"] = c.warmup;
        j["build_ms"] = times;
        j["build_ms_median"] = app::median(times);
        j["prims_ms"] = prims_ms;
        j["convert_ms"] = convert_ms;
        j["timed"] = "build primitive array from the triangles + rtcBuildBVH; not the conversion into sbvh::Tree "
                     "(convert_ms)";
        j["rep_usage"] = usage;  // warm-ups first
        j["load_ms"] = load_ms;
        nlohmann::json params = app::params_json(c.params);
        for (const char* ours : {"spatial_bins", "alpha", "task_cutoff", "parallel_top", "spatial_first"})
            params.erase(ours);  // our builder's, not Embree's
        j["params"] = params;
        app::add_tree_fields(j, hashes, c.verify ? &check : nullptr);
        util::write_file_atomically(c.json_path, j.dump(2) + "\n");
    }
    if (!c.quiet) {
        std::printf("%s: %llu triangles (%llu skipped), Embree %s rtcBuildBVH high quality, %d thread(s)\n",
                    scene.name.c_str(), (unsigned long long)stats.triangles,
                    (unsigned long long)stats.skipped_triangles, RTC_VERSION_STRING, c.params.threads);
        std::printf("  build %.1f ms (median of %d; primitive array %.1f ms), load %.1f ms, conversion %.1f ms "
                    "(not timed)\n",
                    app::median(times), c.reps, app::median(prims_ms), load_ms, app::median(convert_ms));
        const uint64_t valid = stats.triangles - stats.skipped_triangles;
        std::printf("  %u nodes, %u leaves, depth %u, largest leaf %u, %llu references (+%.1f%%), SAH %.4f\n",
                    stats.shape.nodes, stats.shape.leaves, stats.shape.depth, stats.shape.largest_leaf,
                    (unsigned long long)stats.references,
                    100.0 * double(stats.slack_used) / double(std::max<uint64_t>(1, valid)), stats.sah);
        std::printf("  tree hash %s (structure), %s (node order); Embree started %d thread(s)\n",
                    hashes.structure.c_str(), hashes.order.c_str(), most_threads - threads_before);
        if (c.verify) std::printf("  verify: %s\n", sbvh::format_summary(check).c_str());
    }
    if (c.verify && !check.ok) throw std::runtime_error("verification failed: " + std::to_string(check.error_count) + " errors");
}

}  // namespace

void add_build_command(CLI::App& app) {
    auto c = std::make_shared<BuildCommand>();
    sbvh::BuildParams& p = c->params;
    CLI::App* cmd = app.add_subcommand("build", "Time rtcBuildBVH (high quality) on a scene, report as sbvh build does");
    cmd->add_option("scene", c->scene_path, "Scene file (.glb or .gltf)")->required()->check(CLI::ExistingFile);
    cmd->add_option("--reps", c->reps, "Timed builds")->check(CLI::Range(1, 100000))->capture_default_str();
    cmd->add_option("--warmup", c->warmup, "Untimed builds first")->check(CLI::Range(0, 100000))->capture_default_str();
    cmd->add_option("--json", c->json_path, "Write the report as JSON");
    cmd->add_option("--dump", c->dump_path, "Write the tree (docs/tree-format.md)");
    cmd->add_flag("--quiet", c->quiet, "No summary");
    cmd->add_flag("--verify", c->verify, "Check the last tree built with the project's independent verifier");
    // Our builder's options that Embree has too, with our defaults (core/build.h).
    cmd->add_option("--threads", p.threads, "Embree device threads (rtcNewDevice \"threads=N\")")
        ->check(CLI::Range(1, 4096))->capture_default_str();
    cmd->add_option("--min-leaf", p.min_leaf, "Always a leaf at or below this many references")
        ->check(CLI::Range(1u, 1u << 20))->capture_default_str();
    cmd->add_option("--max-leaf", p.max_leaf, "Never a leaf above this many references (Embree: at most 32)")
        ->check(CLI::Range(1u, 32u))->capture_default_str();
    cmd->add_option("--max-depth", p.max_depth, "Embree's maxDepth")->check(CLI::Range(1u, 1024u))->capture_default_str();
    cmd->add_option("--slack", p.slack, "Spare room of the primitive array for spatial splits, fraction of triangles")
        ->check(CLI::Range(0.0, 64.0))->capture_default_str();
    cmd->add_option("--traversal-cost", p.traversal_cost, "SAH traversal cost Ct")
        ->check(CLI::PositiveNumber)->capture_default_str();
    cmd->add_option("--intersection-cost", p.intersection_cost, "SAH intersection cost Ci")
        ->check(CLI::PositiveNumber)->capture_default_str();
    cmd->callback([c] { run_build(*c); });
}

}  // namespace embree_tool
