// labd speed: time from POST /api/runs to the first WebSocket sample; a 2 kHz
// realtime run streamed to 20 WebSocket clients (labd CPU, frames per second,
// samples lost); storing a 60 s, 2 kHz, 3-joint run in SQLite.
//   build/bin/bench_server [--benchmark_filter=Store]
#include "../tests/server/labd_client.hpp"

#include "robustlab/db/database.hpp"
#include "robustlab/server/frames.hpp"
#include "robustlab/sim/model.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <sstream>
#include <unistd.h>

using namespace labd_test;

namespace {

Labd& server() {
  static std::unique_ptr<Labd> d;
  if (!d) d = std::make_unique<Labd>(tempDb("bench-server"));
  return *d;
}

// User + system CPU seconds of a process.
double cpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::istringstream rest(s.substr(s.rfind(')') + 2));
  std::string field;
  double utime = 0, stime = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i) {
    if (i == 14) utime = std::stod(field);
    if (i == 15) stime = std::stod(field);
  }
  return (utime + stime) / static_cast<double>(sysconf(_SC_CLK_TCK));
}

void PostToFirstSample(benchmark::State& state) {
  const auto port = server().port();
  std::vector<double> ms;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = post(port, "/api/runs", {{"scenario", "ch2-regulation"}, {"duration", 0.2}});
    const long long id = r.j().value("id", 0LL);
    WsClient ws(port, "/ws/runs/" + std::to_string(id));
    for (json f = ws.next(); !f.is_null(); f = ws.next())
      if (f["type"] == "samples") break;
    const double dt = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(dt / 1000.0);
    ms.push_back(dt);
    ws.all();
  }
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["max_ms"] = ms.back();
}
BENCHMARK(PostToFirstSample)->UseManualTime()->Iterations(20)->Unit(benchmark::kMillisecond);

// A 10 s realtime run at Ts = 0.5 ms (2 kHz) to 20 clients at once.
void TwentyClients2kHz(benchmark::State& state) {
  const auto port = server().port();
  const int clients = static_cast<int>(state.range(0));
  const double duration = 10;
  for (auto _ : state) {
    const auto r = post(port, "/api/runs", {{"scenario", "ch2-regulation"}, {"duration", duration}});
    const long long id = r.j().value("id", 0LL);
    std::vector<std::unique_ptr<WsClient>> ws;
    for (int i = 0; i < clients; ++i) ws.push_back(std::make_unique<WsClient>(port, "/ws/runs/" + std::to_string(id)));
    const double cpu0 = cpuSeconds(server().pid());
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<std::size_t> full(static_cast<std::size_t>(clients)), frames(static_cast<std::size_t>(clients)),
        decimated(static_cast<std::size_t>(clients));
    std::vector<std::thread> readers;
    for (int i = 0; i < clients; ++i)
      readers.emplace_back([&, i] {
        const auto k = static_cast<std::size_t>(i);
        for (const auto& f : ws[k]->all()) {
          if (f["type"] != "samples") continue;
          ++frames[k];
          if (f["stride"] == 1) full[k] += f["count"].get<std::size_t>();
          else ++decimated[k];
        }
      });
    for (auto& t : readers) t.join();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double cpu = cpuSeconds(server().pid()) - cpu0;
    const auto expected = static_cast<std::size_t>(duration / 0.0005) + 1;
    std::size_t lost = 0, dec = 0, fr = 0;
    for (int i = 0; i < clients; ++i) {
      const auto k = static_cast<std::size_t>(i);
      lost += expected > full[k] ? expected - full[k] : 0;
      dec += decimated[k];
      fr += frames[k];
    }
    state.counters["labd_cpu_pct"] = 100.0 * cpu / wall;
    state.counters["frames_per_s_per_client"] = static_cast<double>(fr) / clients / wall;
    state.counters["samples_lost"] = static_cast<double>(lost);
    state.counters["decimated_frames"] = static_cast<double>(dec);
    state.counters["wall_s"] = wall;
  }
}
BENCHMARK(TwentyClients2kHz)->Arg(20)->Iterations(1)->Unit(benchmark::kSecond);

// The channel layout of a 3-joint run: t, 4 per joint, 3 signals, 4 per joint.
std::vector<rl::lab::Channel> threeJointChannels() {
  std::vector<rl::lab::Channel> ch = {{"t", "s", "time", -1, "time"}};
  for (const char* g : {"q", "qd", "e", "tau"})
    for (int i = 1; i <= 3; ++i) ch.push_back({rl::sim::indexedName(g, i), "rad", g, i - 1, ""});
  for (int i = 1; i <= 3; ++i) ch.push_back({rl::sim::indexedName("s", i), "rad/s", "signal", -1, ""});
  for (const char* g : {"q_true", "dq", "dq_true", "dqd"})
    for (int i = 1; i <= 3; ++i) ch.push_back({rl::sim::indexedName(g, i), "rad", g, i - 1, ""});
  return ch;
}

void StoreRun60s2kHz3Joints(benchmark::State& state) {
  const std::size_t rows = 120001;
  rl::lab::Recorder rec(threeJointChannels(), rows);
  rec.reserveAhead(rows);
  for (std::size_t r = 0; r < rows; ++r) {
    auto row = rec.beginRow();
    row[0] = static_cast<double>(r) * 0.0005;
    for (std::size_t c = 1; c < row.size(); ++c) row[c] = std::sin(0.001 * static_cast<double>(r * c));
    rec.commitRow();
  }
  const auto path = tempDb("bench-store");
  rl::db::Database db(path);
  rl::db::RunRecord meta;
  meta.scenario = "synthetic";
  meta.controller = "smc";
  meta.duration = 60;
  meta.Ts = 0.0005;
  meta.createdAt = rl::db::isoNow();
  meta.params = {{"k", {8, 8, 8}}};
  meta.channels = rl::server::channelsJson(rec.channels());
  double checkpointMs = 0;
  for (auto _ : state) {
    state.PauseTiming();
    meta.id = db.createRun(meta);
    rl::db::RunRecord fin = meta;
    fin.status = "completed";
    fin.endedAt = rl::db::isoNow();
    fin.tEnd = 60;
    fin.steps = 120000;
    fin.events = json::array({{{"t", 1.0}, {"name", "k"}, {"old", {8, 8, 8}}, {"new", {9, 9, 9}}}});
    fin.metrics = json::array({{{"name", "q1"}, {"metrics", {{"rmse", 0.1}}}, {"reasons", json::object()}}});
    state.ResumeTiming();
    db.storeRun(fin, rec, rows);
    state.PauseTiming();
    const auto c0 = std::chrono::steady_clock::now();
    db.checkpoint();
    checkpointMs += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - c0).count();
    state.ResumeTiming();
  }
  state.counters["checkpoint_ms"] = checkpointMs / static_cast<double>(state.iterations());
  state.counters["MB"] = static_cast<double>(rows * rec.channelCount() * 8) / 1e6;
  const auto t0 = std::chrono::steady_clock::now();
  auto back = db.loadSeries(meta.id);
  state.counters["load_ms"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!back || back->published() != rows) state.SkipWithError("stored series did not read back");
}
BENCHMARK(StoreRun60s2kHz3Joints)->Iterations(5)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
