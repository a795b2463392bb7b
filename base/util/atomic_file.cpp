#include "util/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace util {

std::string temporary_path_for(const std::string& path) {
    static std::atomic<unsigned> counter{0};
    const std::filesystem::path p(path);
    const std::string name = "." + p.filename().string() + "." + std::to_string(::getpid()) + "-" +
                             std::to_string(counter++) + ".tmp" + p.extension().string();
    return (p.parent_path() / name).string();
}

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)), temp_(temporary_path_for(path_)) {}

AtomicFile::~AtomicFile() {
    if (!committed_) std::remove(temp_.c_str());
}

void AtomicFile::commit() {
    // fsync before the rename: after a crash the name points at the whole new file or the old one.
    const int fd = ::open(temp_.c_str(), O_RDONLY);
    const bool synced = fd >= 0 && ::fsync(fd) == 0;
    if (fd >= 0) ::close(fd);
    if (!synced) throw std::runtime_error("cannot write '" + path_ + "': the temporary " + temp_ + " is missing");
    if (std::rename(temp_.c_str(), path_.c_str()) != 0)
        throw std::runtime_error("cannot write '" + path_ + "': renaming " + temp_ + " over it failed");
    committed_ = true;
}

void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& fill) {
    AtomicFile file(path);
    {
        std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
        if (!out) throw std::runtime_error("cannot write '" + path + "'");
        fill(out);
        out.flush();
        if (!out) throw std::runtime_error("cannot write '" + path + "'");
    }
    file.commit();
}

void write_file_atomically(const std::string& path, const std::string& contents) {
    write_file_atomically(path, [&](std::ostream& out) { out.write(contents.data(), std::streamsize(contents.size())); });
}

}  // namespace util
