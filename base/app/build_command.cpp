#include "app/build_command.h"

#include "app/build_options.h"
#include "app/commands.h"
#include "app/dump.h"
#include "app/memory_check.h"
#include "app/report.h"
#include "core/verify.h"
#include "scene/scene.h"
#include "util/atomic_file.h"
#include "util/memory.h"
#include "util/stopwatch.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <stdexcept>

namespace app {
namespace {

struct BuildCommand {
    BuildBackend backend;
    std::string scene_path, json_path, dump_path, memory_limit = "auto";
    int reps = 1, warmup = 0;
    bool quiet = false, verify = false;
    sbvh::BuildParams params;
};

void print_summary(const BuildCommand& c, const BuildRun& run, const scene::Scene& scene, const sbvh::BuildStats& stats,
                   const std::vector<double>& times, double load_ms, const TreeHashes& hashes,
                   const sbvh::VerifyReport* check) {
    std::printf("%s: %llu triangles, %s, %d thread(s)\n", scene.name.c_str(), (unsigned long long)stats.triangles,
                c.backend.variant.c_str(), c.params.threads);
    std::printf("  build %.1f ms (median of %d), load %.1f ms\n", median(times), c.reps, load_ms);
    const uint64_t valid = stats.triangles - stats.skipped_triangles;
    std::printf("  %u nodes, %u leaves, depth %u, largest leaf %u, %llu references (+%.1f%%), SAH %.4f\n",
                stats.shape.nodes, stats.shape.leaves, stats.shape.depth, stats.shape.largest_leaf,
                (unsigned long long)stats.references, 100.0 * double(stats.slack_used) / double(std::max<uint64_t>(1, valid)),
                stats.sah);
    std::fputs(run.summary(stats).c_str(), stdout);
    std::printf("  tree hash %s (structure), %s (node order)\n", hashes.structure.c_str(), hashes.order.c_str());
    std::printf("  memory: peak %s resident\n", util::format_bytes(util::peak_resident_bytes()).c_str());
    if (check) std::printf("  verify: %s\n", sbvh::format_summary(*check).c_str());
}

void run_build(const BuildCommand& c) {
    const MemoryLimit limit = resolve_memory_limit(c.memory_limit);
    BuildBytes build_bytes;
    if (c.backend.memory_bytes)
        build_bytes = [&c](uint64_t n) { return c.backend.memory_bytes(n, c.params); };
    const util::Stopwatch load_clock;
    const scene::Scene scene = load_within(c.scene_path, limit, build_bytes);
    const double load_ms = load_clock.ms();
    const uint64_t resident_before_build = util::resident_bytes();
    const std::unique_ptr<BuildRun> run = c.backend.start(scene.triangles, c.params);

    TimedBuild last;
    std::vector<double> times;
    std::map<std::string, std::vector<double>> more_ms;
    nlohmann::json usage = nlohmann::json::array();
    const int total = c.warmup + c.reps;
    for (int i = 0; i < total; ++i) {
        last = run->build();
        usage.push_back(usage_json(last.usage, i < c.warmup));
        if (i >= c.warmup) {
            times.push_back(last.ms);
            for (const auto& [name, ms] : last.more_ms) more_ms[name].push_back(ms);
        }
        if (!c.quiet && total > 1) print_rep_progress(i, c.warmup, total, last.ms);
    }
    if (!c.quiet && total > 1) std::fprintf(stderr, "\n");
    const sbvh::Tree& tree = last.tree;
    sbvh::BuildStats& stats = last.stats;
    sbvh::measure_tree(tree, c.params, stats);  // after the clock: the timed part is construction alone

    sbvh::VerifyReport check;
    if (c.verify) {
        sbvh::VerifyOptions options;
        options.traversal_cost = c.params.traversal_cost;
        options.intersection_cost = c.params.intersection_cost;
        check = sbvh::verify_tree(scene.triangles, tree, options);
    }
    if (!c.dump_path.empty()) write_dump(c.dump_path, scene.triangles, tree);
    const TreeHashes hashes = tree_hashes(tree);
    if (!c.json_path.empty()) {
        nlohmann::json j = stats_json(stats);
        j["scene"] = c.scene_path;
        j["scene_name"] = scene.name;
        j["variant"] = c.backend.variant;
        j["compiler"] = compiler_description();
        run->report(j);
        j["threads"] = c.params.threads;
        j["warmup"] = c.warmup;
        j["build_ms"] = times;
        j["build_ms_median"] = median(times);
        for (const auto& [name, ms] : more_ms) j[name] = ms;
        j["rep_usage"] = usage;  // warm-ups first
        j["load_ms"] = load_ms;
        j["params"] = params_json(c.params, c.backend.tunables, c.backend.refused);
        add_tree_fields(j, hashes, c.verify ? &check : nullptr);
        j["memory"] = memory_json(limit, scene.triangles.size(), build_bytes, resident_before_build);
        util::write_file_atomically(c.json_path, j.dump(2) + "\n");
    }
    if (!c.quiet) print_summary(c, *run, scene, stats, times, load_ms, hashes, c.verify ? &check : nullptr);
    if (c.verify && !check.ok) throw std::runtime_error("verification failed: " + std::to_string(check.error_count) + " errors");
}

}  // namespace

nlohmann::json params_json(const sbvh::BuildParams& p, const std::vector<sbvh::Tunable>& tunables,
                           const std::vector<std::string>& refused) {
    nlohmann::json j = {{"traversal_cost", p.traversal_cost}, {"intersection_cost", p.intersection_cost},
                        {"spatial_bins", p.spatial_bins},     {"alpha", p.alpha},
                        {"min_leaf", p.min_leaf},             {"max_leaf", p.max_leaf},
                        {"max_depth", p.max_depth},           {"slack", p.slack}};
    for (const ParamOption& o : param_options())
        if (std::find(refused.begin(), refused.end(), o.option) != refused.end()) j.erase(o.json_key);
    for (const sbvh::Tunable& t : tunables) j[json_key(t)] = sbvh::tunable_value(p, t);
    return j;
}

void add_build_command(CLI::App& app, BuildBackend backend) {
    auto c = std::make_shared<BuildCommand>();
    c->backend = std::move(backend);
    CLI::App* cmd = app.add_subcommand("build", c->backend.help);
    cmd->add_option("scene", c->scene_path, "Scene file (.glb or .gltf)")->required()->check(CLI::ExistingFile);
    cmd->add_option("--reps", c->reps, "Timed builds")->check(CLI::Range(1, 100000))->capture_default_str();
    cmd->add_option("--warmup", c->warmup, "Untimed builds first")->check(CLI::Range(0, 100000))->capture_default_str();
    cmd->add_option("--json", c->json_path, "Write the report as JSON");
    cmd->add_option("--dump", c->dump_path, "Write the tree (docs/tree-format.md)");
    cmd->add_flag("--quiet", c->quiet, "No summary");
    cmd->add_flag("--verify", c->verify, "Check the last tree built with the independent verifier");
    add_build_options(cmd, c->params, c->backend.tunables, c->backend.refused, c->backend.variant);
    add_memory_option(cmd, c->memory_limit);
    cmd->callback([c] { run_build(*c); });
}

}  // namespace app
