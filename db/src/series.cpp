#include "robustlab/db/series.hpp"

#include "robustlab/db/sqlite.hpp"

#include "series_format.hpp"

#include <algorithm>
#include <exception>
#include <functional>
#include <map>
#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>

namespace rl::db {

using series_format::applyRelation;

void writeSeries(sqlite3* db, long long id, const lab::Recorder& rec, std::size_t from, std::size_t to, bool final) {
  to = std::min(to, rec.published());
  if (to <= from) return;
  Stmt s(db, "INSERT OR REPLACE INTO series (run_id, channel, chunk, first_row, count, data) VALUES (?,?,?,?,?,?)");
  const std::size_t nc = rec.channelCount();
  std::vector<lab::Derivation> rules;
  for (const auto& ch : rec.channels()) rules.push_back(ch.derivation);
  // A store of many row ranges (a whole run at once) encodes them in parallel, one worker per core (at
  // most kWorkers), and inserts them in order on this thread as they are ready; a running run's flush
  // (one or two ranges a second) encodes on this thread alone, leaving the other cores to the run.
  constexpr std::size_t kWorkers = 4, kParallelFrom = 3;
  const std::size_t firstRange = from / kSeriesChunkRows, ranges = (to - 1) / kSeriesChunkRows + 1 - firstRange;
  const std::size_t workers =
      ranges < kParallelFrom ? 0 : std::min({ranges, kWorkers, std::max<std::size_t>(1, std::thread::hardware_concurrency())});
  struct Encoded {
    bool ready = false;
    std::vector<std::string> blobs;
    std::exception_ptr error;
  };
  std::vector<Encoded> done(ranges);
  std::mutex m;
  std::condition_variable cv;
  std::atomic<std::size_t> next{0};
  std::atomic<bool> stop{false};
  auto work = [&] {
    std::vector<double> buf(kSeriesChunkRows * nc);
    std::vector<std::span<const double>> columns(nc);
    for (std::size_t i; !stop && (i = next++) < ranges;) {
      Encoded e;
      try {
        const std::size_t a = (firstRange + i) * kSeriesChunkRows, b = std::min(to, a + kSeriesChunkRows);
        for (std::size_t c = 0; c < nc; ++c) {
          double* col = buf.data() + c * kSeriesChunkRows;
          for (std::size_t r = a; r < b; ++r) col[r - a] = rec.at(r, c);
          columns[c] = std::span<const double>(col, b - a);
        }
        // A chunk that is full, or the run's last, stays: the best encoding. A partial one
        // is rewritten by the next flush: a quick one.
        const bool stays = final || b - a == kSeriesChunkRows;
        e.blobs = encodeChunkGroup(columns, stays, rules, a);
      } catch (...) {
        e.error = std::current_exception();
      }
      e.ready = true;
      std::lock_guard lock(m);
      done[i] = std::move(e);
      cv.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < workers; ++w) pool.emplace_back(work);
  if (workers == 0) work();
  std::exception_ptr failure;
  for (std::size_t i = 0; i < ranges && !failure; ++i) {
    std::vector<std::string> blobs;
    {
      std::unique_lock lock(m);
      cv.wait(lock, [&] { return done[i].ready; });
      if (done[i].error) {
        failure = done[i].error;
        break;
      }
      blobs = std::move(done[i].blobs);
    }
    try {
      const std::size_t k = firstRange + i, a = k * kSeriesChunkRows, b = std::min(to, a + kSeriesChunkRows);
      for (std::size_t c = 0; c < nc; ++c) {
        const std::string& blob = blobs[c];
        s.bind(1, id).bind(2, static_cast<long long>(c)).bind(3, static_cast<long long>(k));
        s.bind(4, static_cast<long long>(a)).bind(5, static_cast<long long>(b - a)).bindBlob(6, blob.data(), blob.size());
        s.run();
      }
    } catch (...) {
      failure = std::current_exception();
    }
  }
  stop = true;
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

std::unique_ptr<lab::Recorder> readSeries(sqlite3* db, long long id, const std::vector<lab::Channel>& layout,
                                          std::size_t first, std::size_t count,
                                          const std::vector<std::size_t>& channels) {
  std::vector<lab::Channel> picked;
  std::string list;
  std::map<std::size_t, std::size_t> column;  // stored channel → column in the result
  for (std::size_t c : channels) {
    if (c >= layout.size()) throw DbError("run " + std::to_string(id) + ": no channel " + std::to_string(c));
    column[c] = picked.size();
    picked.push_back(layout[c]);
    if (!list.empty()) list += ',';
    list += std::to_string(c);
  }
  auto rec = std::make_unique<lab::Recorder>(std::move(picked), count);
  if (count == 0 || channels.empty()) return rec;
  Stmt s(db, "SELECT channel, first_row, count, data FROM series WHERE run_id=?1 AND channel IN (" + list +
                 ") AND first_row < ?2 AND first_row + count > ?3 ORDER BY first_row, channel");
  s.bind(1, id).bind(2, static_cast<long long>(first + count)).bind(3, static_cast<long long>(first));
  const std::size_t nc = channels.size();
  std::vector<std::vector<double>> cols(nc);
  // Channels stored as a relation to others or as a rule (encodeChunkGroup):
  // resolved once the group's chunks are read, referents first (a rule may refer
  // to a rule), from the requested channels or, when a referent was not asked
  // for, from its own chunk.
  std::vector<std::optional<ChunkRelation>> rels(nc);
  std::vector<char> resolved(nc, 0);
  std::map<std::size_t, std::vector<double>> referents;  // stored channel → its values in this group
  Stmt ref(db, "SELECT count, data FROM series WHERE run_id=?1 AND channel=?2 AND first_row=?3");
  std::size_t next = first;  // next row to fill
  long long groupFirst = -1;
  std::size_t groupCount = 0, groupSeen = 0;
  const std::string run = "run " + std::to_string(id) + ": ";
  std::function<std::span<const double>(std::size_t, std::size_t)> value;
  auto resolve = [&](const ChunkRelation& r, std::span<double> out, std::size_t depth) {
    if ((r.kind == 3 || r.kind == 4) && r.row0 != static_cast<std::size_t>(groupFirst))
      throw DbError(run + "series chunk at row " + std::to_string(groupFirst) + " says it starts at row " +
                    std::to_string(r.row0));
    const auto refs = relationReferents(r);
    for (std::size_t k : refs)
      if (k >= layout.size()) throw DbError(run + "series chunk: a relation to a channel the run does not have");
    std::vector<std::span<const double>> in;
    for (std::size_t k : refs) in.push_back(value(k, depth + 1));
    applyRelation(r, in, out);
  };
  value = [&](std::size_t channel, std::size_t depth) -> std::span<const double> {
    if (depth > layout.size()) throw DbError(run + "series chunk: relations that refer to each other");
    if (const auto it = column.find(channel); it != column.end()) {
      const std::size_t k = it->second;
      if (rels[k] && !resolved[k]) {
        resolve(*rels[k], cols[k], depth);
        resolved[k] = 1;
      }
      return cols[k];
    }
    if (const auto it = referents.find(channel); it != referents.end()) return it->second;
    ref.reset();
    ref.bind(1, id).bind(2, static_cast<long long>(channel)).bind(3, groupFirst);
    if (!ref.step())
      throw DbError(run + "series chunk at row " + std::to_string(groupFirst) + " refers to channel " +
                    std::to_string(channel) + ", which is missing");
    if (static_cast<std::size_t>(ref.i64(0)) != groupCount) throw DbError(run + "series chunks of unequal length");
    std::size_t bytes = 0;
    const auto* blob = static_cast<const char*>(ref.blob(1, &bytes));
    const std::string data(blob, bytes);
    ref.reset();
    auto& values = referents[channel];
    values.resize(groupCount);
    if (const auto r = chunkRelation(data.data(), data.size())) resolve(*r, values, depth);
    else decodeChunk(data.data(), data.size(), values);
    return values;
  };
  auto flush = [&] {
    if (groupFirst < 0) return;
    if (groupSeen != nc) throw DbError(run + "series chunk at row " + std::to_string(groupFirst) + " is missing a channel");
    for (std::size_t c = 0; c < nc; ++c) value(channels[c], 0);
    referents.clear();
    const auto g = static_cast<std::size_t>(groupFirst);
    if (g > next) throw DbError("run " + std::to_string(id) + ": series rows " + std::to_string(next) + "… are missing");
    const std::size_t end = std::min(g + groupCount, first + count);
    if (end > next && !rec->reserveAhead(end - next)) throw DbError("out of memory loading run " + std::to_string(id));
    for (std::size_t r = next; r < end; ++r) {
      auto row = rec->beginRow();
      if (row.empty()) throw DbError("out of memory loading run " + std::to_string(id));
      for (std::size_t c = 0; c < nc; ++c) row[c] = cols[c][r - g];
      rec->commitRow();
    }
    next = std::max(next, end);
  };
  while (s.step()) {
    const auto c = static_cast<std::size_t>(s.i64(0));
    const long long f = s.i64(1);
    const auto n = static_cast<std::size_t>(s.i64(2));
    if (f != groupFirst) {
      flush();
      groupFirst = f;
      groupCount = n;
      groupSeen = 0;
    }
    if (n != groupCount) throw DbError("run " + std::to_string(id) + ": series chunks of unequal length");
    std::size_t bytes = 0;
    const void* blob = s.blob(3, &bytes);
    const std::size_t k = column.at(c);
    auto& col = cols[k];
    col.resize(n);
    rels[k] = chunkRelation(blob, bytes);
    resolved[k] = !rels[k];
    if (!rels[k]) decodeChunk(blob, bytes, col);
    ++groupSeen;
  }
  flush();
  if (next < first + count)
    throw DbError("run " + std::to_string(id) + ": series rows " + std::to_string(next) + "… are missing");
  return rec;
}

void convertRawSeries(sqlite3* db) {
  // Raw chunks are exactly count·8 bytes; everything else is already encoded.
  std::vector<long long> rowids;
  {
    Stmt s(db, "SELECT rowid FROM series WHERE length(data) = count * 8");
    while (s.step()) rowids.push_back(s.i64(0));
  }
  Stmt get(db, "SELECT count, data FROM series WHERE rowid=?");
  Stmt put(db, "UPDATE series SET data=? WHERE rowid=?");
  std::vector<double> values;
  for (long long rowid : rowids) {
    get.bind(1, rowid);
    if (!get.step()) continue;
    values.resize(static_cast<std::size_t>(get.i64(0)));
    std::size_t bytes = 0;
    const void* blob = get.blob(1, &bytes);
    decodeChunk(blob, bytes, values);
    get.reset();
    const std::string encoded = encodeChunk(values);
    put.bindBlob(1, encoded.data(), encoded.size()).bind(2, rowid);
    put.run();
  }
}

}  // namespace rl::db
