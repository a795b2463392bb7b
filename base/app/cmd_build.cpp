// sbvh build: the build command (app/build_command.h) timing this binary's variant of
// base/sbvh, with the options of the tunables its patches add.
#include "app/build_command.h"
#include "app/commands.h"
#include "app/runtime.h"
#include "util/stopwatch.h"

#include <cstdio>
#include <memory>

namespace app {
namespace {

class VariantRun : public BuildRun {
public:
    VariantRun(const sbvh::TriangleSoup& triangles, const sbvh::BuildParams& params)
        : triangles_(triangles), params_(params) {
        configure_runtime(params.threads);
    }

    TimedBuild build() override {
        TimedBuild b;
        const util::UsageSnapshot before = util::usage_now();
        const util::Stopwatch clock;
        b.tree = sbvh::build(triangles_, params_, &b.stats);
        b.ms = clock.ms();
        b.usage = util::usage_between(before, util::usage_now());
        return b;
    }

    void report(nlohmann::json& j) const override { j["openmp_runtime"] = runtime_description(); }

    std::string summary(const sbvh::BuildStats& s) const override {
        char line[160];
        std::snprintf(line, sizeof line, "  %llu object splits, %llu spatial splits, %llu slack fallbacks\n",
                      (unsigned long long)s.object_splits, (unsigned long long)s.spatial_splits,
                      (unsigned long long)s.slack_fallbacks);
        return line;
    }

private:
    const sbvh::TriangleSoup& triangles_;
    const sbvh::BuildParams params_;
};

}  // namespace

void add_build_command(CLI::App& app) {
    BuildBackend backend;
    backend.variant = variant_name();
    backend.help = "Build the tree for a scene and report it";
    backend.tunables = sbvh::builder_tunables();
    backend.start = [](const sbvh::TriangleSoup& triangles, const sbvh::BuildParams& params) {
        return std::make_unique<VariantRun>(triangles, params);
    };
    backend.memory_bytes = sbvh::build_memory_bytes;
    add_build_command(app, std::move(backend));
}

}  // namespace app
