// Files that appear whole or not at all. Every file the project writes (reports, tree dumps,
// scenes, images) goes through here, so a reader or a resumed sweep sees either the old file
// or the complete new one, never a part: the bytes go to a hidden temporary beside the target
// (same file system, so the final rename is atomic), are flushed to disk, then renamed over it.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>

namespace util {

// The temporary a write of `path` uses: ".<name>.<pid>-<n>.tmp<ext>" in the same folder,
// unique per process and call, hidden from listings, and ending in the target's extension
// for writers that pick the format from it (OpenImageIO). scripts/sbvhlib/files.py uses the
// same scheme.
std::string temporary_path_for(const std::string& path);

// A reserved temporary for `path`, for writers that open files themselves: write to
// temp_path(), then commit(). The destructor removes the temporary unless it was committed.
class AtomicFile {
public:
    explicit AtomicFile(std::string path);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;

    const std::string& path() const { return path_; }
    const std::string& temp_path() const { return temp_; }
    // Flushes the temporary to disk and renames it over path(). Throws std::runtime_error
    // naming path() on failure (the temporary is then removed).
    void commit();

private:
    std::string path_, temp_;
    bool committed_ = false;
};

// Writes what `fill` puts into the stream. A stream error or an exception from `fill` leaves
// no file and no temporary behind; the error is rethrown, or reported as std::runtime_error
// naming `path`.
void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& fill);
void write_file_atomically(const std::string& path, const std::string& contents);

}  // namespace util
