// A small OpenMP program whose task structure is known, for the task-trace tool and the model
// (tests/test_task_trace.py). At one thread its graph is:
//   root: spin 2 ms, two tasks M (spin 1 ms, two leaf tasks of 3 ms, taskwait, spin 0.5 ms),
//         taskwait, a taskloop of 4 tasks of 1 ms (its taskgroup), a nested parallel for of 3
//         iterations of 1 ms.
// So 10 explicit tasks, 3 taskwaits, one taskgroup, one nested region; work 24 ms, span
// 2 + (1 + 3 + 0.5) + 1 + 1 = 8.5 ms. Spins wait on the clock, so a preempted spin only lasts
// longer.
#include <omp.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>

namespace {

void spin(double ms) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double, std::milli>(ms);
    while (std::chrono::steady_clock::now() < end) {
    }
}

void middle() {
    spin(1);
    for (int i = 0; i < 2; ++i) {
        #pragma omp task
        spin(3);
    }
    #pragma omp taskwait
    spin(0.5);
}

}  // namespace

int main(int argc, char** argv) {
    const int threads = argc > 1 ? std::atoi(argv[1]) : 1;
    omp_set_max_active_levels(2);
    #pragma omp parallel num_threads(threads)
    #pragma omp single
    {
        spin(2);
        for (int i = 0; i < 2; ++i) {
            #pragma omp task
            middle();
        }
        #pragma omp taskwait
        #pragma omp taskloop num_tasks(4)
        for (int i = 0; i < 4; ++i) spin(1);
        #pragma omp parallel for num_threads(threads)
        for (int i = 0; i < 3; ++i) spin(1);
    }
    std::puts("done");
    return 0;
}
