// sbvh-embree build: the sbvh command's build command (app/build_command.h), with its
// options, verification and report, timing rtcBuildBVH instead of a variant of base/sbvh.
//
// Timed per rep, as sbvh build times sbvh::build: the build primitive array made from the
// triangles (our builder makes its reference pool inside its timed call too) and rtcBuildBVH
// with our callbacks writing Embree-side nodes. Not timed: the conversion of those nodes into
// sbvh::Tree (convert_ms), which sbvh::build's time includes for its own tree; a few percent
// of a build at most, reported so it can be added.
#include "app/build_command.h"
#include "tools/embree/bvh.h"
#include "tools/embree/commands.h"
#include "tools/embree/device.h"

#include <algorithm>
#include <cstdio>
#include <memory>

namespace embree_tool {
namespace {

class EmbreeRun : public app::BuildRun {
public:
    EmbreeRun(const sbvh::TriangleSoup& triangles, const sbvh::BuildParams& params)
        : threads_before_(process_threads()),  // the libraries' own, started before Embree's
          device_(params.threads), builder_(device_, triangles, params), params_(params) {}

    app::TimedBuild build() override {
        BuildTimes t;
        app::TimedBuild b;
        b.tree = builder_.build(t);
        b.stats = tree_stats(b.tree, builder_, params_);
        b.ms = t.build_ms;
        b.usage = t.usage;  // the timed part's
        b.more_ms = {{"prims_ms", t.prims_ms}, {"convert_ms", t.convert_ms}};
        most_threads_ = std::max(most_threads_, process_threads());
        return b;
    }

    void report(nlohmann::json& j) const override {
        // Embree does not say how it split each node.
        j["object_splits"] = j["spatial_splits"] = j["slack_fallbacks"] = nullptr;
        j["merged_duplicates"] = builder_.merged_duplicates();
        j["openmp_runtime"] = {{"name", "none"}};  // Embree's threads are TBB's: "runtime"
        j["runtime"] = device_.describe();
        // Threads the process gained from Embree's device and builds: at most threads - 1
        // (TBB workers beside this one) when "threads=N" holds.
        j["embree_threads_started"] = most_threads_ - threads_before_;
        j["embree"] = builder_.describe();
        j["timed"] = "build primitive array from the triangles + rtcBuildBVH; not the conversion into sbvh::Tree "
                     "(convert_ms)";
    }

    std::string summary(const sbvh::BuildStats&) const override {
        char line[160];
        std::snprintf(line, sizeof line, "  Embree %s rtcBuildBVH high quality, started %d thread(s)\n",
                      RTC_VERSION_STRING, most_threads_ - threads_before_);
        return line;
    }

private:
    const int threads_before_;
    int most_threads_ = 0;
    const Device device_;
    BvhBuilder builder_;
    const sbvh::BuildParams params_;
};

}  // namespace

void add_build_command(CLI::App& app) {
    app::BuildBackend backend;
    backend.variant = "Embree";
    backend.help = "Time rtcBuildBVH (high quality) on a scene, report as sbvh build does";
    // Our builder's spatial split search settings mean nothing to Embree's.
    backend.refused = {"--bins", "--alpha"};
    backend.start = [](const sbvh::TriangleSoup& triangles, const sbvh::BuildParams& params) {
        return std::make_unique<EmbreeRun>(triangles, params);
    };
    app::add_build_command(app, std::move(backend));
}

}  // namespace embree_tool
