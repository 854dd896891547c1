// The streaming side of the run manager: subscribers of live and stored runs, the shared
// stored series, and the streamer thread that paces frames to each client (docs/server.md).
#include "robustlab/server/api_error.hpp"
#include "robustlab/server/frames.hpp"
#include "robustlab/server/run_manager.hpp"

#include <chrono>
#include <future>

namespace rl::server {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

bool RunManager::subscribe(long long id, std::shared_ptr<Subscriber> sub) {
  {
    std::lock_guard lock(mutex_);
    auto it = runs_.find(id);
    if (it != runs_.end() && !it->second->deleteRequested()) {
      std::lock_guard subs(it->second->subsMutex_);
      it->second->newSubs_.push_back({std::move(sub)});
      it->second->streaming_.fetch_add(1);
      return true;
    }
  }
  // A stored run: replay it through the same streaming path, over the shared series.
  auto rec = db_.getRun(id, true);
  if (!rec) return false;
  auto r = std::make_shared<LiveRun>();
  r->storedSeries = storedSeries(id);
  if (!r->storedSeries) return false;
  r->meta = *rec;
  r->final_ = *rec;
  r->ended_.store(true);
  r->stored_.store(true);
  r->newSubs_.push_back({std::move(sub)});
  std::lock_guard lock(mutex_);
  replays_.push_back(std::move(r));
  return true;
}

std::shared_ptr<const lab::Recorder> RunManager::storedSeries(long long id) {
  std::promise<std::shared_ptr<const lab::Recorder>> promise;
  std::shared_future<std::shared_ptr<const lab::Recorder>> future;
  bool loader = false;
  {
    std::lock_guard lock(seriesMutex_);
    if (auto it = series_.find(id); it != series_.end())
      if (auto sp = it->second.lock()) return sp;
    if (auto it = loading_.find(id); it != loading_.end()) {
      future = it->second;
    } else {
      future = promise.get_future().share();
      loading_[id] = future;
      loader = true;
    }
  }
  if (!loader) return future.get();  // another reader is loading it: share its copy
  std::shared_ptr<const lab::Recorder> out;
  try {
    const auto run = db_.getRun(id, false);
    if (run) {
      const auto bytes = static_cast<std::size_t>(std::max(0LL, run->rows)) *
                         std::max<std::size_t>(run->channels.size(), 1) * sizeof(double);
      if (!memory_.tryReserve(bytes))
        throw ApiError(503, "busy",
                       "labd's memory for samples is in use (" + std::to_string(memory_.used() >> 20) + " of " +
                           std::to_string(memory_.limit() >> 20) + " MiB); run " + std::to_string(id) + " needs " +
                           std::to_string(bytes >> 20) + " MiB; retry in a moment");
      Reservation reservation(&memory_, bytes);
      std::unique_ptr<lab::Recorder> loaded = db_.loadSeries(id);
      if (loaded) {
        // The budget is given back when the last reader lets go.
        auto holder = std::make_shared<Reservation>(std::move(reservation));
        out = std::shared_ptr<const lab::Recorder>(loaded.release(), [holder](const lab::Recorder* p) {
          delete p;
          holder->reset();
        });
      }
    }
    promise.set_value(out);
  } catch (...) {
    promise.set_exception(std::current_exception());
  }
  {
    std::lock_guard lock(seriesMutex_);
    loading_.erase(id);
    if (out) series_[id] = out;
    std::erase_if(series_, [](const auto& kv) { return kv.second.expired(); });
  }
  return future.get();
}

void RunManager::sendHeader(LiveRun& r, StreamCursor& c) {
  const db::RunRecord snap = r.snapshot(false);
  json h = {{"type", "header"},
            {"run", summaryJson(snap)},
            {"channels", r.meta.channels},
            {"joints", r.meta.joints},
            {"params", r.meta.params},
            {"Ts", r.meta.Ts}};
  c.sub->queue(frameOf(h));
  c.headerSent = true;
}

void RunManager::streamTick(LiveRun& r, bool progressTick) {
  {
    std::lock_guard lock(r.subsMutex_);
    for (auto& c : r.newSubs_) r.cursors_.push_back(std::move(c));
    r.newSubs_.clear();
  }
  // Ended first, then the count: once ended, the count is final. The end is
  // told once it is settled — stored, or known not to be — so that clients
  // never hear "completed" for a run that was then lost.
  const bool ended = r.ended() && r.settled();
  // Tell the run when its last client has gone and when one is back.
  std::erase_if(r.cursors_, [](const StreamCursor& c) { return c.sub->gone(); });
  const bool connected = !r.cursors_.empty();
  if (r.onClients_ && !ended && connected != r.hadClients_) r.onClients_(connected);
  r.hadClients_ = connected;
  const lab::Recorder& rec = r.recorder();
  const std::size_t published = rec.published();
  const std::size_t events = ended ? r.final_.events.size() : r.eventCount();
  while (r.eventFrames_.size() < events) {
    const std::size_t i = r.eventFrames_.size();
    r.eventFrames_.push_back(frameOf({{"type", "event"}, {"event", ended ? r.final_.events.at(i) : r.eventJson(i)}}));
  }
  if (ended && !r.statusFrame_) {
    const auto f = r.final();
    r.statusFrame_ = frameOf({{"type", "status"}, {"status", f.status}, {"t", f.tEnd}, {"cause", f.cause}});
    r.metricsFrame_ = frameOf({{"type", "metrics"}, {"metrics", f.metrics}});
  }
  if (r.cursors_.empty()) {
    r.sharedFrom_ = published;
    r.streaming_.store(0);
    return;
  }

  // Frames of the rows since the previous tick, shared by up-to-date subscribers.
  std::vector<std::pair<std::size_t, std::shared_ptr<const std::string>>> shared;  // (end row, frame)
  auto sharedFrames = [&]() -> const auto& {
    if (shared.empty())
      for (std::size_t a = r.sharedFrom_; a < published; a += limits_.frameRows) {
        const std::size_t b = std::min(published, a + limits_.frameRows);
        shared.emplace_back(b, std::make_shared<const std::string>(samplesFrame(rec, a, b, 1, false)));
      }
    return shared;
  };
  std::shared_ptr<const std::string> progress;
  if (progressTick && !ended && !r.cursors_.empty()) {
    const double t = published ? rec.at(published - 1, 0) : 0.0;
    progress = frameOf({{"type", "progress"}, {"t", t}, {"duration", r.meta.duration}});
  }

  for (auto it = r.cursors_.begin(); it != r.cursors_.end();) {
    StreamCursor& c = *it;
    if (c.sub->gone()) {
      it = r.cursors_.erase(it);
      continue;
    }
    auto push = [&](std::shared_ptr<const std::string> f) { c.sub->queue(std::move(f)); };
    if (!c.headerSent) sendHeader(r, c);
    int room = limits_.queueFrames - c.sub->pending.load();
    // Lag is measured in frames and in the time the bytes handed over and not
    // yet written take at the client's measured pace.
    const double pace = c.sub->bytesPerSecond();
    auto full = [&] {
      if (room <= 0) return true;
      const auto pending = static_cast<double>(c.sub->pendingBytes.load());
      if (pending < static_cast<double>(limits_.queueBytes)) return false;
      if (pace <= 0) return pending >= static_cast<double>(limits_.unmeasuredQueueBytes);
      return pending / pace > limits_.maxLagSeconds;
    };
    // Full-resolution frames of a client catching up: about a quarter of a
    // second of its pace each, so that a slow client's frames stay small.
    const double rowBytes = 12.0 * static_cast<double>(rec.channelCount()) + 4;
    const std::size_t catchUpRows =
        pace > 0 ? std::clamp<std::size_t>(static_cast<std::size_t>(pace * 0.25 / rowBytes), 64, limits_.frameRows)
                 : limits_.frameRows;
    if (full() && c.row < published) {
      c.lagging = true;
      ++it;
      continue;
    }
    if (c.row < published) {
      if (c.lagging) {
        // One decimated frame over everything missed, no bigger than the client
        // takes in about a quarter of a second at its measured pace.
        const std::size_t n = published - c.row;
        const std::size_t rowsAllowed =
            pace > 0 ? std::clamp<std::size_t>(static_cast<std::size_t>(pace * 0.25 / rowBytes), 16, limits_.decimatedRows)
                     : limits_.decimatedRows;
        const std::size_t stride = (n + rowsAllowed - 1) / rowsAllowed;
        push(std::make_shared<const std::string>(samplesFrame(rec, c.row, published, stride, stride > 1)));
        // The next frame starts right after the last row sent.
        const std::size_t count = (n + stride - 1) / stride;
        c.row += (count - 1) * stride + 1;
        c.lagging = false;
        --room;
      } else if (c.row == r.sharedFrom_) {
        for (const auto& [end, frame] : sharedFrames()) {
          if (full()) break;
          push(frame);
          c.row = end;
          --room;
        }
      } else {
        // Catching up (late joiner): the backlog in full-resolution chunks.
        while (!full() && c.row < published) {
          const std::size_t b = std::min(published, c.row + catchUpRows);
          push(std::make_shared<const std::string>(samplesFrame(rec, c.row, b, 1, false)));
          c.row = b;
          --room;
        }
      }
    }
    // Events up to the time of the last sample sent.
    const double tSent = c.row ? rec.at(c.row - 1, 0) : -1.0;
    while (c.event < events && (ended || r.eventTime(c.event) <= tSent)) push(r.eventFrames_[c.event++]);
    if (progress && c.row == published) push(progress);
    if (ended && c.row >= published && c.event >= events) {
      push(r.statusFrame_);
      push(r.metricsFrame_);
      c.sub->finish();
      it = r.cursors_.erase(it);
      continue;
    }
    ++it;
  }
  r.sharedFrom_ = published;
  r.streaming_.store(r.cursors_.size());
}

void RunManager::streamerLoop() {
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / limits_.framesPerSecond));
  auto next = Clock::now();
  long long tick = 0;
  while (!streamerStop_.load()) {
    next += period;
    std::this_thread::sleep_until(next);
    if (Clock::now() > next + 10 * period) next = Clock::now();  // fell far behind: do not burst
    const bool progressTick = (++tick % 6) == 0;
    std::vector<std::shared_ptr<LiveRun>> runs, replays;
    {
      std::lock_guard lock(mutex_);
      for (auto& [id, r] : runs_) runs.push_back(r);
      replays = replays_;
    }
    for (auto& r : runs) streamTick(*r, progressTick);
    for (auto& r : replays) streamTick(*r, false);
    // Drop what is stored and no longer streamed.
    std::vector<std::shared_ptr<LiveRun>> done;
    {
      std::lock_guard lock(mutex_);
      for (auto it = runs_.begin(); it != runs_.end();) {
        LiveRun& r = *it->second;
        bool idle;
        {
          std::lock_guard subs(r.subsMutex_);
          idle = r.streaming_.load() == 0 && r.newSubs_.empty();
        }
        if (r.stored() && idle) {
          done.push_back(it->second);
          it = runs_.erase(it);
        } else {
          ++it;
        }
      }
      std::erase_if(replays_, [](const std::shared_ptr<LiveRun>& r) {
        std::lock_guard subs(r->subsMutex_);
        return r->streaming_.load() == 0 && r->newSubs_.empty();
      });
    }
    for (auto& r : done) r->join();
  }
}

}  // namespace rl::server
