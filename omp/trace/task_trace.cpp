// An OMPT tool that records the task graph of a run (issue 10, step 1): every explicit task's
// creation in its parent, every switch between tasks (so each task's execution segments),
// implicit tasks, parallel regions, taskwait / taskgroup / barrier regions and their waits, and
// worksharing (taskloop) regions, each with a steady-clock timestamp and the thread it ran on.
//
// Loaded by libomp like Archer: OMP_TOOL_LIBRARIES=.../libsbvh_task_trace.so, and the trace goes
// to $SBVH_TASK_TRACE (without it the tool declines, so the run is untouched). libgomp has no
// OMPT, so this traces the clang builds only. Events are kept in per-thread buffers (no lock on
// the hot path) and written once, at the runtime's finalisation, as
//   # header lines
//   thread,t_ns,event,a,b,c,d,site
// with ids assigned here (1, 2, ...; 0 = none) and `site` the construct's return address in the
// program (hex; 0 where OMPT gives none), which tells apart e.g. the recursion's tasks from the
// axis tasks of the same run. Events and their fields:
//   create     parent task, new task, OMPT task flags, has dependences
//   schedule   prior task, prior status (ompt_task_status_t), next task, 0
//   implicit   endpoint (1 begin, 2 end), parallel region, task, team size
//   parallel_begin  encountering task, region, requested team size, flags
//   parallel_end    region, encountering task, flags, 0
//   sync / sync_wait   kind (ompt_sync_region_t), endpoint, region, task
//   work       kind (ompt_work_t), endpoint, task, count
// The tool stands apart from the project's libraries (it is loaded into the process by the
// runtime), so it writes its file itself: to a temporary name, then renamed.
#include <omp-tools.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace {

enum Event : uint8_t { kCreate, kSchedule, kImplicit, kParallelBegin, kParallelEnd, kSync, kSyncWait, kWork };
const char* const kEventNames[] = {"create", "schedule", "implicit", "parallel_begin", "parallel_end",
                                   "sync", "sync_wait", "work"};

struct Record {
    int64_t t_ns;
    uint64_t a, b, c, d;
    const void* site;
    Event event;
};

// Records go into fixed blocks, never moved: a growing vector would copy every record so far
// each time it reallocates, a stall of up to a second inside whichever task is running then,
// which the task graph would count as that task's work.
struct Buffer {
    static constexpr size_t kBlock = size_t(1) << 16;
    uint32_t thread;
    std::vector<std::unique_ptr<Record[]>> blocks;
    size_t used = kBlock;  // records in the last block

    void push(const Record& r) {
        if (used == kBlock) {
            blocks.emplace_back(new Record[kBlock]);
            used = 0;
        }
        blocks.back()[used++] = r;
    }
    template <class F>
    void each(F f) const {
        for (size_t b = 0; b < blocks.size(); ++b)
            for (size_t i = 0, n = b + 1 == blocks.size() ? used : kBlock; i < n; ++i) f(blocks[b][i]);
    }
};

// The tool's state lives on the heap and is never destroyed: the runtime finalises the tool
// from its own exit handler, which may run after this library's static destructors.
struct State {
    std::mutex buffers_mutex;
    std::vector<Buffer*> buffers;
    std::atomic<uint64_t> next_id{1};
    std::atomic<uint32_t> next_thread{0};
    std::string path, runtime;
    std::vector<std::pair<std::string, int>> callbacks;  // name, ompt_set_result_t
    std::chrono::steady_clock::time_point epoch = std::chrono::steady_clock::now();
};
State& g = *new State;

Buffer& buffer() {
    thread_local Buffer* b = nullptr;
    if (!b) {
        b = new Buffer{g.next_thread++, {}};
        std::lock_guard<std::mutex> lock(g.buffers_mutex);
        g.buffers.push_back(b);
    }
    return *b;
}

void record(Event e, uint64_t a, uint64_t b, uint64_t c, uint64_t d, const void* site = nullptr) {
    const int64_t t = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - g.epoch)
                          .count();
    buffer().push({t, a, b, c, d, site, e});
}

// An id for an OMPT data slot, assigned the first time it is seen.
uint64_t id_of(ompt_data_t* data) {
    if (!data) return 0;
    if (data->value == 0) data->value = g.next_id++;
    return data->value;
}

void on_task_create(ompt_data_t* parent, const ompt_frame_t*, ompt_data_t* task, int flags, int has_dependences,
                    const void* site) {
    const uint64_t p = id_of(parent);
    record(kCreate, p, id_of(task), uint64_t(flags), uint64_t(has_dependences), site);
}

void on_task_schedule(ompt_data_t* prior, ompt_task_status_t status, ompt_data_t* next) {
    record(kSchedule, id_of(prior), uint64_t(status), id_of(next), 0);
}

void on_implicit_task(ompt_scope_endpoint_t endpoint, ompt_data_t* parallel, ompt_data_t* task,
                      unsigned int team_size, unsigned int, int) {
    record(kImplicit, uint64_t(endpoint), id_of(parallel), id_of(task), team_size);
}

void on_parallel_begin(ompt_data_t* task, const ompt_frame_t*, ompt_data_t* parallel, unsigned int requested,
                       int flags, const void* site) {
    const uint64_t t = id_of(task);
    record(kParallelBegin, t, id_of(parallel), requested, uint64_t(flags), site);
}

void on_parallel_end(ompt_data_t* parallel, ompt_data_t* task, int flags, const void*) {
    record(kParallelEnd, id_of(parallel), id_of(task), uint64_t(flags), 0);
}

void on_sync_region(ompt_sync_region_t kind, ompt_scope_endpoint_t endpoint, ompt_data_t* parallel,
                    ompt_data_t* task, const void* site) {
    record(kSync, uint64_t(kind), uint64_t(endpoint), id_of(parallel), id_of(task), site);
}

void on_sync_region_wait(ompt_sync_region_t kind, ompt_scope_endpoint_t endpoint, ompt_data_t* parallel,
                         ompt_data_t* task, const void*) {
    record(kSyncWait, uint64_t(kind), uint64_t(endpoint), id_of(parallel), id_of(task));
}

void on_work(ompt_work_t kind, ompt_scope_endpoint_t endpoint, ompt_data_t*, ompt_data_t* task, uint64_t count,
             const void* site) {
    record(kWork, uint64_t(kind), uint64_t(endpoint), id_of(task), count, site);
}

int initialize(ompt_function_lookup_t lookup, int, ompt_data_t*) {
    const auto set_callback = reinterpret_cast<ompt_set_callback_t>(lookup("ompt_set_callback"));
    if (!set_callback) return 0;
    const auto set = [&](ompt_callbacks_t which, ompt_callback_t fn, const char* name) {
        g.callbacks.emplace_back(name, int(set_callback(which, fn)));
    };
    set(ompt_callback_task_create, reinterpret_cast<ompt_callback_t>(&on_task_create), "task_create");
    set(ompt_callback_task_schedule, reinterpret_cast<ompt_callback_t>(&on_task_schedule), "task_schedule");
    set(ompt_callback_implicit_task, reinterpret_cast<ompt_callback_t>(&on_implicit_task), "implicit_task");
    set(ompt_callback_parallel_begin, reinterpret_cast<ompt_callback_t>(&on_parallel_begin), "parallel_begin");
    set(ompt_callback_parallel_end, reinterpret_cast<ompt_callback_t>(&on_parallel_end), "parallel_end");
    set(ompt_callback_sync_region, reinterpret_cast<ompt_callback_t>(&on_sync_region), "sync_region");
    set(ompt_callback_sync_region_wait, reinterpret_cast<ompt_callback_t>(&on_sync_region_wait), "sync_region_wait");
    set(ompt_callback_work, reinterpret_cast<ompt_callback_t>(&on_work), "work");
    return 1;  // non-zero: stay active
}

void finalize(ompt_data_t*) {
    const std::string tmp = g.path + ".tmp";
    FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) {
        std::fprintf(stderr, "sbvh task trace: cannot write %s\n", tmp.c_str());
        return;
    }
    std::fprintf(f, "# sbvh task trace v2\n# runtime %s\n# callbacks", g.runtime.c_str());
    for (const auto& [name, result] : g.callbacks) std::fprintf(f, " %s=%d", name.c_str(), result);
    std::fprintf(f, "\nthread,t_ns,event,a,b,c,d,site\n");
    std::lock_guard<std::mutex> lock(g.buffers_mutex);
    for (const Buffer* b : g.buffers)
        b->each([&](const Record& r) {
            std::fprintf(f, "%u,%lld,%s,%llu,%llu,%llu,%llu,%llx\n", b->thread, (long long)r.t_ns,
                         kEventNames[r.event], (unsigned long long)r.a, (unsigned long long)r.b,
                         (unsigned long long)r.c, (unsigned long long)r.d,
                         (unsigned long long)reinterpret_cast<uintptr_t>(r.site));
        });
    const bool ok = std::fflush(f) == 0 && std::ferror(f) == 0;
    if (std::fclose(f) != 0 || !ok || std::rename(tmp.c_str(), g.path.c_str()) != 0) {
        std::fprintf(stderr, "sbvh task trace: writing %s failed\n", g.path.c_str());
        std::remove(tmp.c_str());
    }
}

}  // namespace

extern "C" ompt_start_tool_result_t* ompt_start_tool(unsigned int, const char* runtime_version) {
    const char* path = std::getenv("SBVH_TASK_TRACE");
    if (!path || !*path) return nullptr;  // declined: the runtime runs without a tool
    g.path = path;
    g.runtime = runtime_version ? runtime_version : "unknown";
    static ompt_start_tool_result_t result = {&initialize, &finalize, {0}};
    return &result;
}
