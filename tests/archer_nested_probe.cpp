// A program that is race-free by construction and has the one pattern only ParallelFor has,
// in the builder's shape: recursive tasks over disjoint halves of shared heap arrays, each
// task opening a nested `parallel for` over three "axes" whose workers write the task's own
// range of per-axis scratch, which the task then reads after the nested region's closing
// barrier before handing the halves of its range to two child tasks (which reuse the same
// memory on other threads). scripts/race_check.py runs it several times under
// ThreadSanitizer + Archer: if the tool reports races in any run, it cannot judge nested
// regions inside tasks (seen with Archer from LLVM 14 and 16), and ParallelFor's nested runs
// are reported as inconclusive instead of passed or failed.
#include <cstdio>
#include <vector>

namespace {

constexpr int kAxes = 3;
std::vector<int> scratch[kAxes];  // like the builder's per-axis scratch: one range per task
std::vector<int> pool;            // like the reference pool: children get disjoint halves

void build(int begin, int end, int depth) {
#pragma omp parallel for num_threads(4)
    for (int a = 0; a < kAxes; ++a)
        for (int i = begin; i < end; ++i) scratch[a][i] = pool[i] * (a + 1) + depth;
    long sum = 0;
    for (int a = 0; a < kAxes; ++a)
        for (int i = begin; i < end; ++i) sum += scratch[a][i];
    for (int i = begin; i < end; ++i) pool[i] = int(sum % 1000) + i;
    if (end - begin < 64) return;
    const int mid = begin + (end - begin) / 2;
#pragma omp task
    build(begin, mid, depth + 1);
#pragma omp task
    build(mid, end, depth + 1);
}

}  // namespace

int main() {
    const int n = 1 << 14;
    pool.assign(n, 1);
    for (auto& s : scratch) s.assign(n, 0);
#pragma omp parallel num_threads(4)
#pragma omp single
    build(0, n, 0);
    std::printf("archer_nested_probe: done\n");
    return 0;
}
