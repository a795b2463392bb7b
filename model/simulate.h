// A scheduling simulator: replays a task graph on P workers the way libomp runs tied tasks, and
// predicts how long the graph takes.
//
// - A worker that creates a task pushes it on its own deque (and pays spawn_ns); a free worker
//   takes the newest task of its own deque, else steals the oldest of another's (and waits
//   steal_ns before it starts), victims tried in a seeded random order.
// - A task at a taskwait / taskgroup end stays on its worker (tied) until what it waits for is
//   done; meanwhile the worker runs other tasks, but only descendants of the waiting task (the
//   OpenMP task scheduling constraint), and resumes it once the task it runs is finished.
// - The root at a region's barrier runs any task until all are done.
// - A Fork (a nested parallel for over n iterations, num_threads(P)) takes its 1-thread time
//   times ceil(n / P) / n plus fork_ns (nested_fork_ns for a region inside another) times
//   log2(P), a tree barrier's depth (libomp), or times P - 1 (fork_linear: libgomp's central
//   barrier, its threads started one by one); both are 1 at P = 2, where they are calibrated.
//   A nested team's other threads come from outside the P workers (the runtime starts new ones).
// Not modelled: memory bandwidth, caches, the cost of a steal that finds nothing, oversubscribed
// cores, and the differences between iterations of a loop (taken as equal).
#pragma once

#include "model/task_graph.h"

#include <cstdint>

namespace model {

struct Costs {
    double spawn_ns = 0;  // per task created, when P > 1 (at P = 1 libomp runs tasks at once)
    double steal_ns = 0;  // per task taken from another worker's deque
    double fork_ns = 0;   // per extra thread of a work-sharing team, per region
    double nested_fork_ns = 0;  // the same for a region inside another (ParallelFor)
    bool fork_linear = false;   // fork cost grows as P - 1 instead of log2(P)
};

struct SimResult {
    double makespan_ns = 0;
    uint64_t steals = 0;
    double busy_ns = 0;  // summed over workers: work, spawn and fork costs
};

SimResult simulate(const TaskGraph& g, int workers, const Costs& costs, uint64_t seed = 1);

// The task scheduling constraint for tied tasks: a worker whose task `waiting` waits may start
// `candidate` only if it descends from it.
bool may_start_during_wait(const TaskGraph& g, uint32_t waiting, uint32_t candidate);

}  // namespace model
