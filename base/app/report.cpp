#include "app/report.h"

#include "app/commands.h"
#include "core/tree_hash.h"
#include "util/hash.h"

#include <cstdio>

#include <algorithm>

namespace app {

std::string compiler_description() {
#if defined(__clang__)
    return std::string("clang ") + __clang_version__;
#elif defined(__GNUC__)
    return std::string("gcc ") + __VERSION__;
#else
    return "unknown";
#endif
}

TreeHashes tree_hashes(const sbvh::Tree& tree) {
    return {util::hex64(sbvh::tree_structure_hash(tree)), util::hex64(sbvh::tree_order_hash(tree))};
}

void add_tree_fields(nlohmann::json& j, const TreeHashes& hashes, const sbvh::VerifyReport* check) {
    j["tree_hash"] = hashes.structure;
    j["tree_order_hash"] = hashes.order;
    if (check)
        j["verify"] = {{"ok", check->ok}, {"errors", check->errors}, {"rays_checked", check->rays_checked},
                       {"points_checked", check->points_checked}};
}

void print_rep_progress(int index, int warmup, int total, double ms) {
    std::fprintf(stderr, "\r  %s %d/%d: %.1f ms   ", index < warmup ? "warm-up" : "rep", index + 1, total, ms);
}

nlohmann::json stats_json(const sbvh::BuildStats& s) {
    const uint64_t valid = s.triangles - s.skipped_triangles;
    const uint64_t slack_room = s.reference_capacity - valid;
    return {{"triangles", s.triangles},
            {"skipped_triangles", s.skipped_triangles},
            {"references", s.references},
            {"duplication_percent", valid ? 100.0 * double(s.references - valid) / double(valid) : 0.0},
            {"reference_capacity", s.reference_capacity},
            {"slack_used", s.slack_used},
            {"slack_used_percent", slack_room ? 100.0 * double(s.slack_used) / double(slack_room) : 0.0},
            {"nodes", s.shape.nodes},
            {"leaves", s.shape.leaves},
            {"depth", s.shape.depth},
            {"largest_leaf", s.shape.largest_leaf},
            {"object_splits", s.object_splits},
            {"spatial_splits", s.spatial_splits},
            {"slack_fallbacks", s.slack_fallbacks},
            {"sah", s.sah}};
}

nlohmann::json usage_json(const util::UsageDelta& u, bool warmup) {
    nlohmann::json j = {{"warmup", warmup},
                        {"wall_ms", u.wall_ms},
                        {"cpu_ms", u.cpu_ms},
                        {"involuntary_switches", u.involuntary_switches}};
    if (u.machine_valid) {
        j["steal_ms"] = u.steal_ms;
        j["foreign_cpu_ms"] = u.foreign_cpu_ms;
    }
    return j;
}

double median(std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t m = v.size() / 2;
    return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

}  // namespace app
