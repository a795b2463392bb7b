#include "model/task_graph.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <unordered_map>
#include <unordered_set>

namespace model {
namespace {

enum class Ev : uint8_t { Create, Schedule, Implicit, ParallelBegin, ParallelEnd, Sync, SyncWait, Work };

struct Event {
    int64_t t;
    uint64_t a, b, c, d;
    uint32_t site;
    Ev ev;
    size_t line;
};

// OMPT constants the graph needs (omp-tools.h; the trace stores them as numbers).
constexpr uint64_t kTaskComplete = 1;    // ompt_task_complete
constexpr uint64_t kScopeBegin = 1;      // ompt_scope_begin
constexpr uint64_t kSyncTaskwait = 5;    // ompt_sync_region_taskwait
constexpr uint64_t kTaskFinal = 0x20000000;  // ompt_task_final
constexpr uint64_t kSyncTaskgroup = 6;   // ompt_sync_region_taskgroup
constexpr uint64_t kWorkLoop = 1;        // ompt_work_loop

[[noreturn]] void fail(const std::string& path, size_t line, const std::string& what) {
    throw std::runtime_error(path + (line ? ":" + std::to_string(line) : std::string()) + ": " + what);
}

Ev event_of(const char* name, const std::string& path, size_t line) {
    static const std::pair<const char*, Ev> names[] = {
        {"create", Ev::Create}, {"schedule", Ev::Schedule}, {"implicit", Ev::Implicit},
        {"parallel_begin", Ev::ParallelBegin}, {"parallel_end", Ev::ParallelEnd}, {"sync", Ev::Sync},
        {"sync_wait", Ev::SyncWait}, {"work", Ev::Work}};
    for (const auto& [n, e] : names)
        if (std::strcmp(n, name) == 0) return e;
    fail(path, line, std::string("unknown event '") + name + "'");
}

std::vector<Event> read_events(const std::string& path, std::vector<std::string>& sites) {
    std::ifstream in(path);
    if (!in) fail(path, 0, "cannot open the trace");
    std::unordered_map<std::string, uint32_t> site_index{{"0", 0}};
    sites = {"0"};
    std::vector<Event> events;
    std::string text;
    size_t line = 0;
    bool versioned = false, columns = false;
    while (std::getline(in, text)) {
        ++line;
        if (text.empty()) continue;
        if (text[0] == '#') {
            if (text.rfind("# sbvh task trace v2", 0) == 0) versioned = true;
            else if (text.rfind("# sbvh task trace", 0) == 0) fail(path, line, "not a v2 task trace (rebuild the trace tool)");
            continue;
        }
        if (!versioned) fail(path, line, "not a task trace of omp/trace/task_trace.cpp (no '# sbvh task trace v2' line)");
        if (!columns) {
            if (text != "thread,t_ns,event,a,b,c,d,site") fail(path, line, "unexpected column line '" + text + "'");
            columns = true;
            continue;
        }
        char name[32], site[32];
        unsigned long long thread, a, b, c, d;
        long long t;
        if (std::sscanf(text.c_str(), "%llu,%lld,%31[a-z_],%llu,%llu,%llu,%llu,%31s", &thread, &t, name, &a, &b, &c, &d,
                        site) != 8)
            fail(path, line, "malformed record '" + text + "'");
        if (thread != 0)
            fail(path, line, "a second thread (" + std::to_string(thread) +
                                 "): the task graph is read from a 1-thread run (--threads 1)");
        if (!events.empty() && t < events.back().t) fail(path, line, "time goes backwards");
        auto [it, added] = site_index.emplace(site, uint32_t(sites.size()));
        if (added) sites.push_back(site);
        events.push_back({t, a, b, c, d, it->second, event_of(name, path, line), line});
    }
    if (!versioned || !columns) fail(path, line, "no trace records");
    return events;
}

struct Region {
    size_t begin, end;  // event indices of parallel_begin / parallel_end
    bool has_tasks;
};

// A task's open stretch of own work: ns and the trace events inside it.
struct Stretch {
    double ns = 0;
    uint64_t events = 0;
};

}  // namespace

double total_work_ns(const TaskGraph& g) {
    double w = 0;
    for (const Task& t : g.tasks)
        for (const Op& op : t.ops)
            if (op.kind == OpKind::Work || op.kind == OpKind::Fork) w += op.ns;
    return w;
}

TaskGraph read_trace(const std::string& path, const TraceOptions& options) {
    TaskGraph g;
    const std::vector<Event> ev = read_events(path, g.sites);
    if (options.builds < 1) throw std::runtime_error("read_trace: builds must be at least 1");

    // The initial task (the program's first implicit task) and every parallel region it or
    // anything else opens, with whether explicit tasks were created inside.
    uint64_t initial = 0;
    for (const Event& e : ev)
        if (e.ev == Ev::Implicit && e.a == kScopeBegin) {
            initial = e.c;
            break;
        }
    if (!initial) fail(path, 0, "no initial task in the trace");
    std::unordered_map<uint64_t, size_t> open;  // region id -> index in `regions`
    std::vector<Region> regions;
    std::vector<size_t> stack;
    std::vector<size_t> top_level;  // regions opened by the initial task
    for (size_t i = 0; i < ev.size(); ++i) {
        const Event& e = ev[i];
        if (e.ev == Ev::ParallelBegin) {
            open[e.b] = regions.size();
            if (e.a == initial) top_level.push_back(regions.size());
            stack.push_back(regions.size());
            regions.push_back({i, 0, false});
        } else if (e.ev == Ev::ParallelEnd) {
            auto it = open.find(e.a);
            if (it == open.end() || stack.empty() || stack.back() != it->second)
                fail(path, e.line, "parallel_end without its parallel_begin");
            regions[it->second].end = i;
            stack.pop_back();
            if (!stack.empty() && regions[it->second].has_tasks) regions[stack.back()].has_tasks = true;
            open.erase(it);
        } else if (e.ev == Ev::Create && !stack.empty()) {
            regions[stack.back()].has_tasks = true;
        }
    }
    if (!stack.empty()) fail(path, 0, "a parallel region never ends (the traced run did not finish)");
    if (top_level.size() < size_t(options.builds))
        fail(path, 0, "fewer parallel regions (" + std::to_string(top_level.size()) + ") than builds (" +
                          std::to_string(options.builds) + ")");

    // The builds of the process are separated by the longest gaps between its top-level regions
    // (each build starts with its serial set-up); the last build is the one read.
    std::vector<std::pair<int64_t, size_t>> gaps;  // gap before top_level[k], k
    for (size_t k = 1; k < top_level.size(); ++k)
        gaps.push_back({ev[regions[top_level[k]].begin].t - ev[regions[top_level[k - 1]].end].t, k});
    std::sort(gaps.begin(), gaps.end(), std::greater<>());
    size_t first = 0;
    for (int k = 0; k + 1 < options.builds; ++k) first = std::max(first, gaps[size_t(k)].second);
    const size_t w0 = regions[top_level[first]].begin, w1 = regions[top_level.back()].end;
    g.window_ns = double(ev[w1].t - ev[w0].t);
    g.events = w1 - w0 + 1;

    std::unordered_map<uint64_t, uint32_t> task_of{{initial, 0}};  // trace task id -> graph task
    // Final tasks run included in their creator (OpenMP: a final task's descendants are
    // included; where the variants use final, the task itself is undeferred too, if(false)):
    // they are no task of the graph, their work and spawns are their creator's, and their own
    // taskwaits, which wait only for included descendants, are no wait of the creator's. At 1
    // thread every task is flagged undeferred, so the flag that tells is ompt_task_final; an
    // undeferred task that is not final (if(false) alone) is taken as deferred.
    std::unordered_set<uint64_t> included;
    g.tasks.emplace_back();
    std::vector<Stretch> stretch(1);
    const double delta = options.event_overhead_ns;
    auto flush = [&](uint32_t task) {
        Stretch& s = stretch[task];
        if (s.ns > 0 || s.events > 0) {
            const double ns = std::max(0.0, s.ns - delta * double(s.events));
            if (ns > 0) g.tasks[task].ops.push_back({OpKind::Work, ns});
        }
        s = {};
    };
    auto graph_task = [&](uint64_t id, size_t line) {
        auto it = task_of.find(id);
        if (it == task_of.end()) fail(path, line, "task " + std::to_string(id) + " was never created");
        return it->second;
    };
    std::unordered_map<size_t, size_t> region_at;  // begin event index -> region
    for (size_t r = 0; r < regions.size(); ++r) region_at[regions[r].begin] = r;

    uint32_t current = 0;
    int64_t last_t = ev[w0].t;
    std::vector<uint64_t> team_regions;  // open regions with tasks (their implicit task is the root)
    for (size_t i = w0; i <= w1; ++i) {
        const Event& e = ev[i];
        stretch[current].ns += double(e.t - last_t);
        last_t = e.t;
        switch (e.ev) {
            case Ev::ParallelBegin: {
                const Region& r = regions[region_at.at(i)];
                flush(current);
                if (r.has_tasks) {
                    if (current != 0)
                        fail(path, e.line, "a parallel region with tasks inside a task: not modelled");
                    g.has_team_region = true;
                    team_regions.push_back(e.b);
                    break;
                }
                // A work-sharing region: one Fork op, its 1-thread time less the tool's events.
                uint32_t iterations = 0;
                for (size_t j = r.begin; j <= r.end; ++j)
                    if (ev[j].ev == Ev::Work && ev[j].a == kWorkLoop && ev[j].b == kScopeBegin) {
                        iterations = uint32_t(ev[j].d);
                        break;
                    }
                const double ns = double(ev[r.end].t - e.t) - delta * double(r.end - r.begin + 1);
                g.tasks[current].ops.push_back({OpKind::Fork, std::max(0.0, ns), 0, std::max(1u, iterations),
                                                current != 0 || !team_regions.empty()});
                ++g.forks;
                last_t = ev[r.end].t;
                i = r.end;
                continue;
            }
            case Ev::ParallelEnd:
                if (!team_regions.empty() && team_regions.back() == e.a) {
                    flush(current);
                    g.tasks[0].ops.push_back({OpKind::Barrier});
                    team_regions.pop_back();
                    current = 0;
                }
                break;
            case Ev::Implicit:
                // The implicit task of a region with tasks is the root's timeline (one thread).
                if (e.a == kScopeBegin && !team_regions.empty()) task_of[e.c] = 0;
                break;
            case Ev::Create: {
                const uint32_t parent = graph_task(e.a, e.line);
                if (e.c & kTaskFinal) {
                    if (!task_of.emplace(e.b, parent).second) fail(path, e.line, "task created twice");
                    included.insert(e.b);
                    break;
                }
                flush(parent);
                const uint32_t child = uint32_t(g.tasks.size());
                Task t;
                t.parent = int32_t(parent);
                t.site = e.site;
                t.level = g.tasks[parent].level + 1;
                g.tasks.push_back(std::move(t));
                stretch.emplace_back();
                g.tasks[parent].ops.push_back({OpKind::Spawn, 0, child});
                if (!task_of.emplace(e.b, child).second) fail(path, e.line, "task created twice");
                break;
            }
            case Ev::Schedule: {
                const uint32_t prior = graph_task(e.a, e.line);
                if (e.b == kTaskComplete) flush(prior);
                current = graph_task(e.c, e.line);
                break;
            }
            case Ev::Sync:
                if (e.b != kScopeBegin && e.a != kSyncTaskgroup) break;
                if (included.count(e.d)) break;
                if (e.a == kSyncTaskwait) {
                    const uint32_t t = graph_task(e.d, e.line);
                    flush(t);
                    g.tasks[t].ops.push_back({OpKind::Wait});
                } else if (e.a == kSyncTaskgroup) {
                    const uint32_t t = graph_task(e.d, e.line);
                    flush(t);
                    g.tasks[t].ops.push_back({e.b == kScopeBegin ? OpKind::GroupBegin : OpKind::GroupEnd});
                }
                break;
            case Ev::SyncWait:
            case Ev::Work:
                break;
        }
        ++stretch[current].events;  // the tool's cost of this event falls after its timestamp
    }
    flush(current);
    if (current != 0) fail(path, ev[w1].line, "the build ends inside a task");

    // The recursion's sites are those whose tasks create tasks; a recursion task is one level
    // deeper in the BVH than its creator, any other task (an axis search) at its creator's depth.
    g.recursive_site.assign(g.sites.size(), false);
    for (const Task& t : g.tasks)
        for (const Op& op : t.ops)
            if (op.kind == OpKind::Spawn && &t != &g.tasks[0]) g.recursive_site[t.site] = true;
    for (size_t i = 1; i < g.tasks.size(); ++i) {
        Task& t = g.tasks[i];
        t.depth = g.tasks[size_t(t.parent)].depth + (g.recursive_site[t.site] ? 1 : 0);
    }
    return g;
}

}  // namespace model
