// The small helpers of base/util: the hashes against their published test vectors, atomic
// writes that leave the old file or the whole new one, never a part or a temporary, and the
// internal checks that the test builds compile in.
#include "util/atomic_file.h"
#include "util/check.h"
#include "util/hash.h"
#include "util/memory.h"
#include "util/resource_usage.h"
#include "util/stopwatch.h"
#include "util/uninitialized_array.h"

#include "temp_files.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

namespace fs = std::filesystem;

namespace {

fs::path test_dir() {
    const fs::path dir = fs::path(SBVH_TEST_TMP) / "util" / ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

uint64_t fnv(const std::string& s) {
    util::Fnv1a h;
    h.add(s.data(), s.size());
    return h.value();
}

}  // namespace

// FNV-1a 64-bit test vectors of the FNV reference (Noll's test suite).
TEST(Hash, Fnv1aMatchesTheReferenceVectors) {
    EXPECT_EQ(fnv(""), 0xcbf29ce484222325ull);
    EXPECT_EQ(fnv("a"), 0xaf63dc4c8601ec8cull);
    EXPECT_EQ(fnv("foobar"), 0x85944171f73967e8ull);
    util::Fnv1a le;
    le.add_u32_le(0x64636261u);  // "abcd" in little-endian byte order
    EXPECT_EQ(le.value(), fnv("abcd"));
}

// The first outputs of splitmix64 from seeds 0 and 1234567, as Vigna's reference
// implementation (prng.di.unimi.it/splitmix64.c) prints them.
TEST(Hash, SplitMix64MatchesTheReference) {
    util::SplitMix64 zero{0};
    EXPECT_EQ(zero.next(), 0xe220a8397b1dcdafull);
    EXPECT_EQ(zero.next(), 0x6e789e6aa1b965f4ull);
    util::SplitMix64 r{1234567};
    EXPECT_EQ(r.next(), 6457827717110365317ull);
    EXPECT_EQ(r.next(), 3203168211198807973ull);
    EXPECT_EQ(r.next(), 9817491932198370423ull);
    for (int i = 0; i < 1000; ++i) {
        const double u = r.uniform();
        ASSERT_GE(u, 0.0);
        ASSERT_LT(u, 1.0);
    }
}

TEST(Hash, Hex64IsSixteenLowerCaseDigits) {
    EXPECT_EQ(util::hex64(0), "0000000000000000");
    EXPECT_EQ(util::hex64(0xDEADBEEFull), "00000000deadbeef");
    EXPECT_EQ(util::hex64(~0ull), "ffffffffffffffff");
}

TEST(Memory, SizesParseInBinaryUnits) {
    EXPECT_EQ(util::parse_bytes("1000"), 1000u);
    EXPECT_EQ(util::parse_bytes("64k"), 64u << 10);
    EXPECT_EQ(util::parse_bytes("512M"), 512u << 20);
    EXPECT_EQ(util::parse_bytes("8G"), uint64_t(8) << 30);
    EXPECT_EQ(util::parse_bytes("8GiB"), uint64_t(8) << 30);
    EXPECT_EQ(util::parse_bytes("8gb"), uint64_t(8) << 30);
    EXPECT_EQ(util::parse_bytes("2T"), uint64_t(2) << 40);
    for (const char* bad : {"", "G", "-1", "1.5G", "8Q", "8 G", "99999999999999999999", "20000000T"})
        EXPECT_FALSE(util::parse_bytes(bad).has_value()) << bad;
}

TEST(Memory, SizesPrintInBinaryUnits) {
    EXPECT_EQ(util::format_bytes(900), "900 B");
    EXPECT_EQ(util::format_bytes(1536), "1.50 KiB");
    EXPECT_EQ(util::format_bytes(uint64_t(6) << 30), "6.00 GiB");
}

// The process's own readings: what it holds grows by what it touches.
TEST(Memory, ResidentBytesSeeTouchedPages) {
    const uint64_t before = util::resident_bytes();
    ASSERT_GT(before, 0u);
    // Through a volatile pointer, so that no compiler leaves the block out.
    const size_t size = size_t(64) << 20;
    const std::unique_ptr<char[]> block(new char[size]);
    volatile char* const touch = block.get();
    for (size_t i = 0; i < size; i += 4096) touch[i] = 1;
    const uint64_t now = util::resident_bytes();
    EXPECT_GE(now, before + (48u << 20));
    EXPECT_GE(util::peak_resident_bytes(), now);  // read after: the peak only grows
    const std::optional<uint64_t> available = util::available_memory_bytes();
    ASSERT_TRUE(available.has_value());  // Linux since 3.14
    EXPECT_GT(*available, 0u);
    EXPECT_EQ(touch[4096 * 7], 1);
}

TEST(AtomicFile, TemporaryIsHiddenBesideTheTargetAndKeepsItsExtension) {
    const std::string t = util::temporary_path_for("/some/dir/image.exr");
    const fs::path p(t);
    EXPECT_EQ(p.parent_path(), "/some/dir");
    EXPECT_EQ(p.extension(), ".exr");
    EXPECT_EQ(p.filename().string().rfind(".image.exr.", 0), 0u) << t;
    EXPECT_NE(util::temporary_path_for("/x/a.json"), util::temporary_path_for("/x/a.json"));  // unique per call
}

TEST(AtomicFile, WritesWholeFilesAndReplacesOldOnes) {
    const fs::path dir = test_dir();
    const fs::path f = dir / "report.json";
    util::write_file_atomically(f.string(), std::string("first\n"));
    EXPECT_EQ(read(f), "first\n");
    util::write_file_atomically(f.string(), [](std::ostream& out) { out << "second\n"; });
    EXPECT_EQ(read(f), "second\n");
    EXPECT_TRUE(leftover_temporaries(dir).empty());
}

TEST(AtomicFile, AFailedWriteKeepsTheOldFileAndLeavesNoTemporary) {
    const fs::path dir = test_dir();
    const fs::path f = dir / "cell.json";
    util::write_file_atomically(f.string(), std::string("old"));
    EXPECT_THROW(util::write_file_atomically(f.string(),
                                             [](std::ostream& out) {
                                                 out << "half of the new";
                                                 throw std::runtime_error("the writer failed");
                                             }),
                 std::runtime_error);
    EXPECT_EQ(read(f), "old");
    EXPECT_TRUE(leftover_temporaries(dir).empty());

    // A folder where the file should go: the rename fails, the message names the target.
    const fs::path blocked = dir / "blocked.json";
    fs::create_directories(blocked / "inside");
    try {
        util::write_file_atomically(blocked.string(), std::string("x"));
        ADD_FAILURE() << "writing over a folder must fail";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find(blocked.string()), std::string::npos) << e.what();
    }
    EXPECT_TRUE(fs::is_directory(blocked / "inside"));
    EXPECT_TRUE(leftover_temporaries(dir).empty());

    // No such folder: nothing is created.
    EXPECT_THROW(util::write_file_atomically((dir / "no" / "such" / "x.json").string(), std::string("x")),
                 std::runtime_error);
    EXPECT_FALSE(fs::exists(dir / "no"));
}

TEST(AtomicFile, UncommittedFilesVanish) {
    const fs::path dir = test_dir();
    std::string temp;
    {
        util::AtomicFile file((dir / "image.png").string());
        temp = file.temp_path();
        std::ofstream(temp) << "pixels";
        EXPECT_TRUE(fs::exists(temp));
    }
    EXPECT_FALSE(fs::exists(temp));
    EXPECT_FALSE(fs::exists(dir / "image.png"));
}

TEST(Stopwatch, CountsForward) {
    const util::Stopwatch clock;
    const double a = clock.ms();
    const double b = clock.ms();
    EXPECT_GE(a, 0.0);
    EXPECT_GE(b, a);
}

TEST(ResourceUsage, ABusyLoopIsCpuTimeOfThisProcess) {
    // Spin until the process has used 60 ms of CPU (by its own count), however loaded the
    // machine is: a share of the wall time would fail under make test's parallel jobs. A count
    // that never grows ends the loop after 20 s of wall time and fails below.
    const util::UsageSnapshot a = util::usage_now();
    const util::Stopwatch clock;
    volatile double x = 0;
    util::UsageDelta d;
    do {
        for (int i = 0; i < 100000; ++i) x = x + 1.0;
        d = util::usage_between(a, util::usage_now());
    } while (d.cpu_ms < 60.0 && clock.ms() < 20000.0);
    EXPECT_GE(d.cpu_ms, 60.0);
    // One thread spinning cannot use more CPU than wall time, give or take the clocks' resolution.
    EXPECT_GE(d.wall_ms, 60.0);
    EXPECT_LT(d.cpu_ms, 1.2 * d.wall_ms + 10.0);
    EXPECT_GE(d.involuntary_switches, 0);
    ASSERT_TRUE(d.machine_valid) << "/proc/stat unreadable";
    EXPECT_GE(d.steal_ms, 0.0);
    EXPECT_GE(d.foreign_cpu_ms, 0.0);
}

// The test builds have the internal checks (SBVH_DCHECKS, tests/CMakeLists.txt): an index past
// a work array's end aborts with the condition and its place instead of reading past it.
TEST(InternalChecks, AreCompiledIntoTheTestsAndAbortWithThePlace) {
#if !defined(SBVH_DCHECKS)
    FAIL() << "the tests are compiled without SBVH_DCHECKS";
#endif
    util::UninitializedArray<int> a(3);
    a[2] = 7;
    EXPECT_EQ(a[2], 7);
    EXPECT_DEATH(a[3] = 1, "uninitialized_array.h:[0-9]+: internal check failed: i < size_");
    EXPECT_DEATH(SBVH_CHECK(a.size() == 4), "internal check failed: a.size\\(\\) == 4");
}
