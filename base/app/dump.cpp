#include "app/dump.h"

#include "util/atomic_file.h"

#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <vector>

namespace app {
namespace {

// Values are encoded byte by byte, so the files are little-endian whatever the host is.
class Writer {
public:
    explicit Writer(std::ostream& out) : out_(out) { buf_.reserve(kChunk); }
    void u32(uint32_t v) {
        for (int i = 0; i < 4; ++i) buf_.push_back(char((v >> (8 * i)) & 0xffu));
        if (buf_.size() >= kChunk) flush();
    }
    void f32(float f) {
        uint32_t v;
        std::memcpy(&v, &f, 4);  // keeps every bit, NaN payloads included
        u32(v);
    }
    void bytes(const char* p, size_t n) { buf_.insert(buf_.end(), p, p + n); }
    void flush() {
        out_.write(buf_.data(), std::streamsize(buf_.size()));
        buf_.clear();
    }

private:
    static constexpr size_t kChunk = 1 << 20;
    std::ostream& out_;
    std::vector<char> buf_;
};

class Reader {
public:
    Reader(std::ifstream& in, const std::string& path) : in_(in), path_(path) {}
    uint32_t u32() {
        if (pos_ + 4 > buf_.size()) refill();
        const auto* p = reinterpret_cast<const unsigned char*>(buf_.data() + pos_);
        pos_ += 4;
        return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
    }
    float f32() {
        const uint32_t v = u32();
        float f;
        std::memcpy(&f, &v, 4);
        return f;
    }

private:
    // Every record is a multiple of 4 bytes and the length was checked up front, so a
    // short read here means the file changed or the device failed.
    void refill() {
        buf_.erase(buf_.begin(), buf_.begin() + std::ptrdiff_t(pos_));
        pos_ = 0;
        const size_t have = buf_.size();
        buf_.resize(have + kChunk);
        in_.read(buf_.data() + have, std::streamsize(kChunk));
        buf_.resize(have + size_t(in_.gcount()));
        if (buf_.size() < 4) throw std::runtime_error("'" + path_ + "': read error");
    }
    static constexpr size_t kChunk = 1 << 20;
    std::ifstream& in_;
    const std::string& path_;
    std::vector<char> buf_;
    size_t pos_ = 0;
};

uint32_t checked_count(size_t n, const char* what, const std::string& path) {
    if (n > std::numeric_limits<uint32_t>::max())
        throw std::runtime_error("cannot write '" + path + "': too many " + what + " for the format");
    return uint32_t(n);
}

}  // namespace

void write_dump(const std::string& path, const sbvh::TriangleSoup& triangles, const sbvh::Tree& tree) {
    const uint32_t n_tri = checked_count(triangles.size(), "triangles", path);
    const uint32_t n_nodes = checked_count(tree.nodes.size(), "nodes", path);
    const uint32_t n_refs = checked_count(tree.references.size(), "references", path);

    util::write_file_atomically(path, [&](std::ostream& out) {
        Writer w(out);
        w.bytes(kDumpMagic, sizeof kDumpMagic);
        w.u32(kDumpVersion);
        w.u32(n_tri);
        w.u32(n_nodes);
        w.u32(n_refs);
        for (const sbvh::Triangle& t : triangles)
            for (const sbvh::Vec3& v : t.v) {
                w.f32(v.x);
                w.f32(v.y);
                w.f32(v.z);
            }
        for (const sbvh::Node& n : tree.nodes) {
            w.f32(n.box.lo.x);
            w.f32(n.box.lo.y);
            w.f32(n.box.lo.z);
            w.f32(n.box.hi.x);
            w.f32(n.box.hi.y);
            w.f32(n.box.hi.z);
            w.u32(n.a);
            w.u32(n.b);
            w.u32(n.count);
        }
        for (uint32_t r : tree.references) w.u32(r);
        w.flush();
    });
}

Dump read_dump(const std::string& path) {
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) throw std::runtime_error("cannot open dump '" + path + "'");
    const std::streamoff length = in.tellg();
    in.seekg(0);
    if (length < 0 || !in) throw std::runtime_error("cannot read dump '" + path + "'");
    if (length < std::streamoff(kDumpHeaderBytes))
        throw std::runtime_error("dump '" + path + "' is truncated: " + std::to_string(length) +
                                 " bytes, the header alone is " + std::to_string(kDumpHeaderBytes));

    char magic[8];
    in.read(magic, 8);
    if (!in || std::memcmp(magic, kDumpMagic, 8) != 0)
        throw std::runtime_error("'" + path + "' is not a tree dump (no SBVHDUMP magic)");
    Reader r(in, path);
    const uint32_t version = r.u32();
    if (version != kDumpVersion)
        throw std::runtime_error("dump '" + path + "' has version " + std::to_string(version) +
                                 ", this program reads version " + std::to_string(kDumpVersion));
    const uint32_t n_tri = r.u32(), n_nodes = r.u32(), n_refs = r.u32();
    // Sizes are checked before anything is allocated, so a corrupt header cannot ask for
    // gigabytes.
    const uint64_t expected = kDumpHeaderBytes + n_tri * kDumpTriangleBytes + n_nodes * kDumpNodeBytes +
                              n_refs * kDumpReferenceBytes;
    if (uint64_t(length) != expected)
        throw std::runtime_error("dump '" + path + "' is " +
                                 (uint64_t(length) < expected ? "truncated" : "longer than its header says") +
                                 ": expected " + std::to_string(expected) + " bytes for " +
                                 std::to_string(n_tri) + " triangles, " + std::to_string(n_nodes) +
                                 " nodes and " + std::to_string(n_refs) + " references, found " +
                                 std::to_string(length));

    Dump d;
    d.triangles.resize(n_tri);
    for (sbvh::Triangle& t : d.triangles)
        for (sbvh::Vec3& v : t.v) {
            v.x = r.f32();
            v.y = r.f32();
            v.z = r.f32();
        }
    d.tree.nodes.resize(n_nodes);
    for (sbvh::Node& n : d.tree.nodes) {
        n.box.lo.x = r.f32();
        n.box.lo.y = r.f32();
        n.box.lo.z = r.f32();
        n.box.hi.x = r.f32();
        n.box.hi.y = r.f32();
        n.box.hi.z = r.f32();
        n.a = r.u32();
        n.b = r.u32();
        n.count = r.u32();
    }
    d.tree.references.resize(n_refs);
    for (uint32_t& ref : d.tree.references) ref = r.u32();
    return d;
}

}  // namespace app
