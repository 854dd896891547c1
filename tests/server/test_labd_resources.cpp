// Regression tests of issue 18 (labd hardening), against a real labd
// subprocess: memory on demand, blocking work off the I/O threads, runs that
// stop, descriptors that run out.
#include "labd_client.hpp"
#include "labd_hardening.hpp"

#include "robustlab/db/database.hpp"

#include "../../server/src/sessions.hpp"

#include <sqlite3.h>

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/resource.h>

#include <algorithm>
#include <atomic>
#include <fstream>
#include <iterator>
#include <sstream>

using namespace labd_test;

namespace {

// Resident memory of a process in MiB (VmRSS), or -1.
double rssMiB(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atof(line.substr(6).c_str()) / 1024.0;
  return -1;
}

// CPU seconds (user + system) a process has used so far.
double cpuSeconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = all.rfind(')');
  std::istringstream rest(all.substr(close + 2));
  std::string field;
  double ticks = 0;
  for (int i = 3; i <= 15 && rest >> field; ++i)
    if (i == 14 || i == 15) ticks += std::atof(field.c_str());
  return ticks / static_cast<double>(sysconf(_SC_CLK_TCK));
}

}  // namespace

// Two runs of 1760 s took 1 GB at once (the recorder was zero-filled for the
// whole duration); now memory grows with what is recorded.
TEST(LabdMemory, LongRunsTakeMemoryAsTheyRecordNotForTheirWholeDuration) {
  // 1000 s (the longest run a preset allows at Ts = 0.5 ms) of ch2-regulation is 19 channels ×
  // 2e6 rows ≈ 290 MiB at its end: two fit in 800 MiB, a third does not.
  Labd d(tempDb("longruns"), {"--memory-budget", "800"});
  const auto p = d.port();
  const double before = rssMiB(d.pid());
  const long long a = startRun(p, {{"duration", 1000}});
  const long long b = startRun(p, {{"duration", 1000}});
  ASSERT_GT(a, 0);
  ASSERT_GT(b, 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const double during = rssMiB(d.pid());
  EXPECT_LT(during - before, 150) << "RSS went from " << before << " to " << during << " MiB";
  // A third one does not fit the memory budget: a clear 503, not an out-of-memory kill.
  const auto c = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"duration", 1000}});
  EXPECT_EQ(c.status, 503) << c.body;
  EXPECT_EQ(c.j().value("error", ""), "busy");
  EXPECT_NE(c.j().value("detail", "").find("MiB"), std::string::npos) << c.body;
  post(p, "/api/runs/" + std::to_string(a) + "/stop", json::object());
  post(p, "/api/runs/" + std::to_string(b) + "/stop", json::object());
}

// 40 concurrent POSTs got 23 runs past the cap of 16.
TEST(LabdMemory, TheRunCapHoldsUnderConcurrentStarts) {
  Labd d(tempDb("cap"));
  const auto p = d.port();
  std::atomic<int> created{0}, refused{0}, other{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < 40; ++i)
    threads.emplace_back([&] {
      const auto r = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"duration", 30}});
      if (r.status == 201) ++created;
      else if (r.status == 409) ++refused;
      else ++other;
    });
  for (auto& t : threads) t.join();
  EXPECT_EQ(created.load(), 16);
  EXPECT_EQ(refused.load(), 24);
  EXPECT_EQ(other.load(), 0);
  EXPECT_LE(get(p, "/api/health").j().value("runs_active", 99), 16);
  const json listing = get(p, "/api/runs?limit=100").j();
  for (const auto& r : listing["runs"])
    post(p, "/api/runs/" + std::to_string(r["id"].get<long long>()) + "/stop", json::object());
}

// 40 idle WebSocket clients of an 18 MB stored run took 1.5 GiB (a copy each).
TEST(LabdMemory, ReplaysOfAStoredRunShareOneCopy) {
  Labd d(tempDb("replays"));
  const auto p = d.port();
  const long long id = startRun(p, {{"mode", "fast"}, {"duration", 60}});  // 120001 rows × 19 channels
  ASSERT_TRUE(waitStored(p, id, 120).value("stored", false));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let the run leave memory
  const double before = rssMiB(d.pid());
  std::vector<std::unique_ptr<WsClient>> clients;
  for (int i = 0; i < 40; ++i) clients.push_back(std::make_unique<WsClient>(p, "/ws/runs/" + std::to_string(id), "", 8192));
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  const double during = rssMiB(d.pid());
  // Shared: one copy of the 17 MiB series, not one each (40 × 17 MiB = 680 MiB). What each idle client
  // may hold is its queue of frames until its pace is known, up to 4 MiB (the streamer's
  // unmeasuredQueueBytes): 160 MiB for 40, measured here at 130–185 MiB in all.
  EXPECT_LT(during - before, 40 * 4 + 80) << "RSS went from " << before << " to " << during << " MiB with 40 idle replays";
  EXPECT_EQ(get(p, "/api/health").status, 200);
}

// Exports were built whole in memory (CSV of an 87 MiB run: 480 MiB peak).
TEST(LabdMemory, ExportsAreStreamed) {
  Labd d(tempDb("exports"));
  const auto p = d.port();
  const long long id = startRun(p, {{"mode", "fast"}, {"duration", 60}});
  ASSERT_TRUE(waitStored(p, id, 180).value("stored", false));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const double before = rssMiB(d.pid());
  double peak = before;
  std::atomic<bool> done{false};
  std::thread watch([&] {
    while (!done) {
      peak = std::max(peak, rssMiB(d.pid()));
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  std::vector<std::thread> exports;
  std::atomic<int> chunked{0};
  std::vector<std::size_t> sizes(6);
  for (int i = 0; i < 6; ++i)
    exports.emplace_back([&, i] {
      const auto out = rawExchange(p, "GET /api/runs/" + std::to_string(id) + "/export.csv HTTP/1.1\r\nHost: 127.0.0.1\r\n"
                                      "Connection: close\r\n\r\n");
      if (out.find("Transfer-Encoding: chunked") != std::string::npos) ++chunked;
      sizes[static_cast<std::size_t>(i)] = out.size();
    });
  for (auto& t : exports) t.join();
  done = true;
  watch.join();
  EXPECT_EQ(chunked.load(), 6);
  for (auto s : sizes) EXPECT_GT(s, 20u << 20);  // the whole CSV came
  EXPECT_LT(peak - before, 120) << "RSS went from " << before << " to " << peak << " MiB during 6 exports";
}

// ---------------------------------------------------------------------------
// Item 5: blocking work is off the I/O threads.

TEST(LabdWorkers, HealthAnswersWhileExportsAreBuilt) {
  Labd d(tempDb("workers"));
  const auto p = d.port();
  const long long id = startRun(p, {{"mode", "fast"}, {"duration", 60}});
  ASSERT_TRUE(waitStored(p, id, 180).value("stored", false));
  std::vector<std::thread> exports;
  for (int i = 0; i < 6; ++i)
    exports.emplace_back([&] {
      rawExchange(p, "GET /api/runs/" + std::to_string(id) + "/export.json HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n");
    });
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  double worst = 0;
  for (int i = 0; i < 10; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(get(p, "/api/health").status, 200);
    worst = std::max(worst, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  for (auto& t : exports) t.join();
  // Generous (the machine is shared): the bar is "not seconds" (it was 9.9 s).
  EXPECT_LT(worst, 1.5) << "health took " << worst << " s while exports ran";
}

// ---------------------------------------------------------------------------
// Item 6: unstoppable runs.

TEST(LabdRuns, SpeedHasAFloorAndStopWakesASlowRun) {
  Labd d(tempDb("slowspeed"));
  const auto p = d.port();
  for (double speed : {1e-300, 1e-4, 0.0099}) {
    const auto r = post(p, "/api/runs", {{"scenario", "ch2-regulation"}, {"speed", speed}});
    EXPECT_EQ(r.status, 400) << speed;
    EXPECT_EQ(r.j().value("error", ""), "out_of_range");
    EXPECT_NE(r.j().value("detail", "").find("[0.01, 100]"), std::string::npos) << r.body;
  }
  const long long id = startRun(p, {{"speed", 0.01}, {"duration", 10}});
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(post(p, "/api/runs/" + std::to_string(id) + "/stop", json::object()).status, 200);
  const json run = waitEnded(p, id, 20);
  EXPECT_EQ(run["status"], "stopped");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  // SIGTERM with a slow run: labd stops it and exits.
  startRun(p, {{"speed", 0.01}, {"duration", 100}});
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(d.terminate(), 0);
}

// ---------------------------------------------------------------------------
// Item 7: out of file descriptors.

// The acceptor hung for good (1 run in 8 of the test below): making room, the
// tracker looked at a busy session whose connection ended on another thread at
// that moment; the tracker's reference was then the last, and the session's
// destructor took the tracker's lock, already held. Here the session ends
// exactly then, every time.
namespace {

class EndsWhileLookedAt : public rl::server::TrackedSession {
 public:
  std::shared_ptr<EndsWhileLookedAt>* owner = nullptr;
  std::shared_ptr<rl::server::ConnectionTracker> tracker;
  std::list<std::weak_ptr<rl::server::TrackedSession>>::iterator it;
  ~EndsWhileLookedAt() override { tracker->removeHttp(it); }
  bool idle() const override {
    owner->reset();  // the connection ends on another thread: the tracker holds the last reference
    return false;
  }
  void closeIfIdle() override {}
};

}  // namespace

TEST(LabdConnections, MakingRoomWhileABusyConnectionEndsDoesNotDeadlock) {
  auto tracker = std::make_shared<rl::server::ConnectionTracker>(4);
  auto session = std::make_shared<EndsWhileLookedAt>();
  session->owner = &session;
  session->tracker = tracker;
  session->it = tracker->addHttp(session);
  ASSERT_EQ(tracker->count(), 1u);
  auto done = std::make_shared<std::atomic<int>>(-1);
  std::thread([tracker, done] { *done = tracker->evictIdle() ? 1 : 0; }).detach();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (*done < 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_GE(done->load(), 0) << "evictIdle deadlocked on the tracker's own lock";
  EXPECT_EQ(done->load(), 0) << "no session was idle";
  EXPECT_EQ(tracker->count(), 0u) << "the ended session left the tracker";
}

TEST(LabdConnections, OutOfDescriptorsDoesNotSpinAndHealthStillAnswers) {
  Labd d(tempDb("nofile"), {}, [] {
    rlimit rl{256, 256};
    setrlimit(RLIMIT_NOFILE, &rl);
  });
  const auto p = d.port();
  net::io_context ioc;
  std::vector<std::unique_ptr<tcp::socket>> idle;
  for (int i = 0; i < 400; ++i) {
    auto s = std::make_unique<tcp::socket>(ioc);
    beast::error_code ec;
    s->connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), p), ec);
    if (!ec) idle.push_back(std::move(s));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const double cpu0 = cpuSeconds(d.pid());
  std::this_thread::sleep_for(std::chrono::seconds(2));
  const double cpu = cpuSeconds(d.pid()) - cpu0;
  EXPECT_LT(cpu, 0.8) << "labd used " << cpu << " s of CPU in 2 s with 400 idle connections (it spun on accept)";
  const auto t0 = std::chrono::steady_clock::now();
  const auto h = get(p, "/api/health");
  EXPECT_EQ(h.status, 200);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  ASSERT_TRUE(d.alive());
}

// ---------------------------------------------------------------------------
// Items 8–10, 12: storage.
