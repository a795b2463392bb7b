// The task graph of one build, read from a 1-thread task trace (omp/trace/task_trace.cpp), as
// the scheduling model sees it: each task is a sequence of operations on its own timeline (work,
// spawning a child, waiting for children, a fork-join region of a work-sharing loop), with the
// trace tool's own cost taken out of every duration.
//
// At one thread libomp runs every explicit task at once, nested in its creator, so the trace is
// one timeline: a task's own work is the time it is the current task, and a child's place in its
// parent is where the parent was when it created it.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace model {

enum class OpKind : uint8_t {
    Work,        // ns of the task's own work
    Spawn,       // create task `child`
    Wait,        // taskwait: until every child created so far has completed
    GroupBegin,  // taskgroup (a taskloop's implicit one)
    GroupEnd,    // until every task created in the group, and their descendants, completed
    Fork,        // a parallel region running a work-sharing loop of `iterations` (ns: its time at 1 thread)
    Barrier,     // the end of a parallel region with tasks: until every task has completed
};

struct Op {
    OpKind kind;
    double ns = 0;            // Work, Fork
    uint32_t child = 0;       // Spawn
    uint32_t iterations = 0;  // Fork
    bool nested = false;      // Fork: opened inside another parallel region (ParallelFor's)
};

struct Task {
    int32_t parent = -1;  // -1: the root (the build's initial task)
    uint32_t site = 0;    // index into TaskGraph::sites: which construct created it
    int32_t level = 0;    // nesting level in the task tree (root 0)
    int32_t depth = 0;    // depth in the BVH: recursion tasks count, axis tasks share their creator's
    std::vector<Op> ops;
};

struct TaskGraph {
    std::vector<Task> tasks;          // tasks[0] is the root
    std::vector<std::string> sites;   // construct return addresses; sites[0] = none (the root)
    std::vector<bool> recursive_site; // a site some of whose tasks create tasks: the recursion
    double window_ns = 0;             // first to last parallel region of the build, as traced
    uint64_t events = 0;              // trace events inside the window
    uint64_t forks = 0;               // work-sharing regions (Fork ops)
    bool has_team_region = false;     // a parallel region with explicit tasks
};

struct TraceOptions {
    int builds = 1;                  // builds in the traced process (warm-ups + reps); the last is read
    double event_overhead_ns = 0;    // the trace tool's cost per event, taken out of durations
};

// Throws std::runtime_error naming the file and the line for a trace it cannot read: not a v2
// trace, more than one thread, events out of order, unbalanced tasks or regions.
TaskGraph read_trace(const std::string& path, const TraceOptions& options);

// Every task's total own work (Work and Fork at one thread), in ns.
double total_work_ns(const TaskGraph& g);

}  // namespace model
