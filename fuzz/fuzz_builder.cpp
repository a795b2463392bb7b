// Fuzz target: the serial builder on any triangle soup (fuzz_input.h), with any parameters.
// It must not crash, and the tree must pass the independent verifier (core/verify.h) and be
// the same tree when built again; anything else aborts, which libFuzzer reports as a crash.
#include "fuzz_input.h"

#include "core/tree_hash.h"
#include "core/verify.h"

#include <cstdio>
#include <cstdlib>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const fuzz::SoupInput in = fuzz::soup_from_bytes(data, size, 1000);
    sbvh::BuildStats stats;
    const sbvh::Tree tree = sbvh::build(in.soup, in.params, &stats);

    sbvh::VerifyOptions options;
    options.rays = 64;  // a few of each of the verifier's four kinds of ray; speed over depth
    options.samples_per_triangle = 1;
    const sbvh::VerifyReport report = sbvh::verify_tree(in.soup, tree, options);
    if (!report.ok) {
        std::fprintf(stderr, "fuzz_builder: %zu triangles, the tree fails verification:\n%s\n", in.soup.size(),
                     sbvh::format_summary(report).c_str());
        std::abort();
    }
    if (stats.references > stats.reference_capacity || stats.triangles != in.soup.size()) {
        std::fprintf(stderr, "fuzz_builder: statistics out of range (%llu references in a pool of %llu)\n",
                     (unsigned long long)stats.references, (unsigned long long)stats.reference_capacity);
        std::abort();
    }
    if (sbvh::tree_order_hash(sbvh::build(in.soup, in.params)) != sbvh::tree_order_hash(tree)) {
        std::fprintf(stderr, "fuzz_builder: the same soup built twice gave two trees\n");
        std::abort();
    }
    return 0;
}
