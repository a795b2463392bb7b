// What a failed or finished atomic write may leave behind: nothing. util::AtomicFile's
// temporaries are hidden files ".<name>.<pid>-<n>.tmp<ext>" beside the target.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

inline std::vector<std::string> leftover_temporaries(const std::filesystem::path& dir) {
    std::vector<std::string> out;
    if (!std::filesystem::is_directory(dir)) return out;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        const std::string name = e.path().filename().string();
        if (name.size() > 1 && name[0] == '.' && name.find(".tmp") != std::string::npos) out.push_back(name);
    }
    return out;
}
