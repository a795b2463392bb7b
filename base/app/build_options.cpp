#include "app/build_options.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>

namespace app {
namespace {

// The value of tunable `t` written as `text`: an integer in its range, or its word.
int64_t parse_tunable(const sbvh::Tunable& t, const std::string& text) {
    if (t.word && text == t.word) return t.word_value;
    errno = 0;
    char* end = nullptr;
    const long long v = std::strtoll(text.c_str(), &end, 10);
    const std::string range = "an integer in [" + std::to_string(t.min_value) + ", " + std::to_string(t.max_value) +
                              "]" + (t.word ? std::string(" or '") + t.word + "'" : std::string());
    if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE || v < t.min_value || v > t.max_value)
        throw CLI::ValidationError("--" + std::string(t.name), "'" + text + "' is not " + range);
    return v;
}

std::string default_text(const sbvh::Tunable& t) {
    if (t.word && t.default_value == t.word_value) return t.word;
    return std::to_string(t.default_value);
}

}  // namespace

const std::vector<ParamOption>& param_options() {
    static const std::vector<ParamOption> options = {
        {"--threads", "threads"},          {"--bins", "spatial_bins"},   {"--alpha", "alpha"},
        {"--min-leaf", "min_leaf"},        {"--max-leaf", "max_leaf"},   {"--max-depth", "max_depth"},
        {"--slack", "slack"},              {"--traversal-cost", "traversal_cost"},
        {"--intersection-cost", "intersection_cost"}};
    return options;
}

std::string json_key(const sbvh::Tunable& t) {
    std::string key = t.name;
    std::replace(key.begin(), key.end(), '-', '_');
    return key;
}

void add_build_options(CLI::App* cmd, sbvh::BuildParams& p, const std::vector<sbvh::Tunable>& tunables,
                       const std::vector<std::string>& refused, const std::string& builder) {
    std::vector<CLI::Option*> options = {
        cmd->add_option("--threads", p.threads, "Threads the builder may use (NoOpenMP uses one)")
            ->check(CLI::Range(1, 4096)),
        // Limited here to what the spatial split search supports, so that a report's value is
        // the one the build used.
        cmd->add_option("--bins", p.spatial_bins, "Spatial split bins per axis")
            ->check(CLI::Range(sbvh::kMinSpatialBins, sbvh::kMaxSpatialBins)),
        cmd->add_option("--alpha", p.alpha, "Spatial split overlap threshold, fraction of A(root)")
            ->check(CLI::NonNegativeNumber),
        cmd->add_option("--min-leaf", p.min_leaf, "Always a leaf at or below this many references")
            ->check(CLI::Range(1u, 1u << 20)),
        cmd->add_option("--max-leaf", p.max_leaf, "Never a leaf above this many references")
            ->check(CLI::Range(1u, 1u << 20)),
        cmd->add_option("--max-depth", p.max_depth, "Depth at which nodes become leaves")
            ->check(CLI::Range(1u, 1024u)),
        cmd->add_option("--slack", p.slack, "Extra reference room for duplicates, fraction of triangles")
            ->check(CLI::Range(0.0, 64.0)),
        cmd->add_option("--traversal-cost", p.traversal_cost, "SAH traversal cost Ct")->check(CLI::PositiveNumber),
        cmd->add_option("--intersection-cost", p.intersection_cost, "SAH intersection cost Ci")
            ->check(CLI::PositiveNumber)};
    for (CLI::Option* o : options) {
        o->capture_default_str();
        const std::string name = o->get_name();
        if (std::find(refused.begin(), refused.end(), name) == refused.end()) continue;
        o->group("");  // out of the help
        o->check(CLI::Validator(
            [name, builder](std::string&) {
                return name + " is an option of the project's builder that " + builder + " cannot honour";
            },
            ""));
    }
    for (const sbvh::Tunable& t : tunables) {
        const std::string help = std::string(t.help) + " (" + std::to_string(t.min_value) + " to " +
                                 std::to_string(t.max_value) + (t.word ? std::string(", or ") + t.word : "") + ")";
        cmd->add_option_function<std::string>(
               "--" + std::string(t.name), [&p, t](const std::string& text) { p.tunables[t.name] = parse_tunable(t, text); },
               help)
            ->default_str(default_text(t));
    }
}

}  // namespace app
