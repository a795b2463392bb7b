#include "app/tuning.h"

#include "app/commands.h"

#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

namespace app {
namespace {

// The variable's text: the environment's, else the variant's declared default (one of the
// space-separated VAR=VALUE items of variant_default_setting()), else "".
std::string setting(const std::string& var) {
    const char* env = std::getenv(var.c_str());
    if (env && *env) return env;
    std::istringstream declared(variant_default_setting());
    const std::string prefix = var + "=";
    for (std::string item; declared >> item;)
        if (item.compare(0, prefix.size(), prefix) == 0) return item.substr(prefix.size());
    return "";
}

uint32_t count(const std::string& var, const std::string& text) {
    const bool digits = !text.empty() && text.size() <= 10 && text.find_first_not_of("0123456789") == std::string::npos;
    const unsigned long long value = digits ? std::strtoull(text.c_str(), nullptr, 10) : 0;
    if (!digits || value > 0xffffffffull)
        throw std::invalid_argument(var + "='" + text + "' is not a non-negative integer below 2^32");
    return uint32_t(value);
}

}  // namespace

void apply_tuning(sbvh::BuildParams& p) {
    if (const std::string t = setting("SBVH_TASK_CUTOFF"); !t.empty()) p.task_cutoff = count("SBVH_TASK_CUTOFF", t);
    if (const std::string t = setting("SBVH_PARALLEL_TOP"); !t.empty())
        p.parallel_top = t == "auto" ? sbvh::kParallelTopAuto : int64_t(count("SBVH_PARALLEL_TOP", t));
    if (const std::string t = setting("SBVH_SPATIAL_FIRST"); !t.empty())
        p.spatial_first = count("SBVH_SPATIAL_FIRST", t) != 0;
    if (const std::string t = setting("SBVH_SERIAL_BOTTOM"); !t.empty()) p.serial_bottom = count("SBVH_SERIAL_BOTTOM", t);
    if (const std::string t = setting("SBVH_NODE_CHUNK"); !t.empty()) p.node_chunk = count("SBVH_NODE_CHUNK", t);
}

}  // namespace app
