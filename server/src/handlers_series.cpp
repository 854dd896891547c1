// A run's samples and exports (GET /api/runs/{id}/series, export.csv, export.json)
// and several runs on a common time grid (GET /api/compare).
#include "handler_util.hpp"
#include "handlers.hpp"

#include "robustlab/lab/output.hpp"
#include "robustlab/server/frames.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

namespace rl::server {

using nlohmann::json;

namespace {
constexpr int kMaxCompare = 8;
}  // namespace

std::vector<RunData> compareRuns(ApiServices& svc, RouteContext& ctx) {
  auto it = ctx.query.find("ids");
  if (it == ctx.query.end() || it->second.empty())
    throw ApiError(400, "bad_request", "query parameter 'ids' is required, e.g. ?ids=3,4");
  const auto idText = splitList(it->second);
  if (idText.size() > static_cast<std::size_t>(kMaxCompare))
    throw ApiError(400, "out_of_range", "at most " + std::to_string(kMaxCompare) + " runs can be compared; got " +
                                           std::to_string(idText.size()));
  std::vector<RunData> data;
  for (const auto& text : idText) {
    long long id = 0;
    const auto res = std::from_chars(text.data(), text.data() + text.size(), id);
    if (res.ec != std::errc() || res.ptr != text.data() + text.size() || id <= 0)
      throw ApiError(400, "wrong_type", "ids: '" + text + "' is not a run id (a positive integer)");
    try {
      data.push_back(runData(svc, id, true));
    } catch (const ApiError& e) {
      throw ApiError(404, "not_found", e.what());
    }
  }
  return data;
}

Response getRunSeries(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  auto d = runData(svc, id, true);
  const auto& rec = d.series();
  std::vector<std::size_t> cols;
  std::vector<std::string> names;
  std::vector<std::string> allNames;
  for (const auto& c : rec.channels()) allNames.push_back(c.name);
  if (auto it = ctx.query.find("channels"); it != ctx.query.end() && !it->second.empty()) {
    for (const auto& name : splitList(it->second)) {
      const int c = rec.channelIndex(name);
      if (c < 0) throw ApiError(400, "unknown_parameter", "unknown channel '" + name + "'; allowed: " + join(allNames), allNames);
      cols.push_back(static_cast<std::size_t>(c));
      names.push_back(name);
    }
  } else {
    for (std::size_t c = 0; c < rec.channelCount(); ++c) cols.push_back(c);
    names = allNames;
  }
  const auto from = numberParam(ctx.query, "from"), to = numberParam(ctx.query, "to");
  const auto maxPoints = static_cast<std::size_t>(intParam(ctx.query, "max_points", 2000, 2, 1'000'000'000));
  const auto [a, b] = rowRange(rec, d.rows(), from, to);
  const std::size_t total = b - a;
  std::string out = "{\"channels\":" + dumpJson(json(names)) + ",\"data\":[";
  const bool decimate = total > maxPoints;
  const std::size_t buckets = maxPoints / 2;
  for (std::size_t k = 0; k < cols.size(); ++k) {
    out += k ? ",[" : "[";
    const std::size_t c = cols[k];
    if (!decimate) {
      for (std::size_t r = a; r < b; ++r) {
        if (r > a) out += ',';
        appendNumber(out, rec.at(r, c));
      }
    } else {
      // Per bucket, the channel's minimum and maximum in time order; the time
      // channel gets the bucket's first and last instants.
      bool firstOut = true;
      for (std::size_t i = 0; i < buckets; ++i) {
        const std::size_t lo = a + total * i / buckets, hi = a + total * (i + 1) / buckets;
        if (lo >= hi) continue;
        std::size_t iMin = lo, iMax = lo;
        if (c == 0) {
          iMin = lo;
          iMax = hi - 1;
        } else {
          for (std::size_t r = lo; r < hi; ++r) {
            const double v = rec.at(r, c);
            if (v < rec.at(iMin, c) || std::isnan(rec.at(iMin, c))) iMin = r;
            if (v > rec.at(iMax, c) || std::isnan(rec.at(iMax, c))) iMax = r;
          }
        }
        const std::size_t r1 = std::min(iMin, iMax), r2 = std::max(iMin, iMax);
        if (!firstOut) out += ',';
        firstOut = false;
        appendNumber(out, rec.at(r1, c));
        out += ',';
        appendNumber(out, rec.at(r2, c));
      }
    }
    out += ']';
  }
  out += "],\"decimated\":";
  out += decimate ? "true" : "false";
  out += ",\"total\":" + std::to_string(total) + ",\"first\":" + std::to_string(a) + "}";
  Response r;
  r.body = std::move(out);
  return r;
}

namespace {

constexpr std::size_t kPieceRows = 4096;  // rows per streamed piece of an export

// Where an export reads its rows: a run in memory (live, or ended and not yet
// left memory), or pages of a stored run read from the database as they are
// sent — an export never holds a whole run.
struct ExportSource {
  ApiServices* svc = nullptr;
  long long id = 0;
  std::shared_ptr<LiveRun> live;  // keeps the live run's recorder
  std::size_t rows = 0;
  std::vector<lab::Channel> channels;

  // Rows [a, a + n) of `cols` (all when empty): a recorder whose row 0 is a.
  std::shared_ptr<const lab::Recorder> page(std::size_t a, std::size_t n, std::vector<std::size_t> cols) const {
    if (live) return nullptr;  // read in place
    auto rec = svc->db.loadRows(id, a, n, std::move(cols));
    if (!rec || rec->published() < std::min(n, rows - a))
      throw std::runtime_error("run " + std::to_string(id) + " changed while it was exported");
    return rec;
  }
};

ExportSource exportSource(ApiServices& svc, long long id, db::RunRecord& record) {
  ExportSource src;
  src.svc = &svc;
  src.id = id;
  auto d = runData(svc, id, false);
  record = d.record;
  src.live = d.live;
  if (d.live) {
    src.rows = d.rows();
    src.channels = d.live->recorder().channels();
  } else {
    src.rows = static_cast<std::size_t>(std::max(0LL, d.record.rows));
    for (const auto& c : d.record.channels)
      src.channels.push_back({c.value("name", ""), c.value("unit", ""), c.value("group", ""), c.value("joint", -1),
                              c.value("description", "")});
  }
  return src;
}

}  // namespace

// Streamed: header, then pieces of kPieceRows rows (byte-identical to labctl's CSV).
Response getRunCsv(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  db::RunRecord record;
  auto src = std::make_shared<ExportSource>(exportSource(svc, id, record));
  auto next = std::make_shared<std::size_t>(0);
  auto headerSent = std::make_shared<bool>(false);
  Response r;
  r.contentType = "text/csv; charset=utf-8";
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"run-" + std::to_string(id) + ".csv\"");
  r.stream = [src, next, headerSent]() -> std::optional<std::string> {
    std::ostringstream os;
    if (!*headerSent) {
      *headerSent = true;
      lab::Recorder names(src->channels, 0);
      lab::writeCsvHeader(names, os);
      return os.str();
    }
    if (*next >= src->rows) return std::nullopt;
    const std::size_t a = *next, n = std::min(kPieceRows, src->rows - a);
    if (src->live) {
      lab::writeCsvRows(src->live->recorder(), os, a, a + n);
    } else {
      const auto page = src->page(a, n, {});
      lab::writeCsvRows(*page, os, 0, n);
    }
    *next = a + n;
    return os.str();
  };
  return r;
}

// Streamed: the run, the channels, then each channel's column in pieces.
Response getRunJson(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  db::RunRecord record;
  auto src = std::make_shared<ExportSource>(exportSource(svc, id, record));
  struct State {
    std::string head;
    std::size_t channel = 0, row = 0;
    bool headSent = false, done = false;
  };
  auto st = std::make_shared<State>();
  st->head = "{\"run\":" + dumpJson(detailJson(record)) + ",\"channels\":" + dumpJson(channelsJson(src->channels)) +
             ",\"data\":[";
  Response r;
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"run-" + std::to_string(id) + ".json\"");
  r.stream = [src, st]() -> std::optional<std::string> {
    if (!st->headSent) {
      st->headSent = true;
      return std::move(st->head);
    }
    if (st->done) return std::nullopt;
    std::string out;
    if (st->channel >= src->channels.size()) {
      st->done = true;
      return std::string("]}");
    }
    const std::size_t c = st->channel;
    if (st->row == 0) out += c ? ",[" : "[";
    const std::size_t a = st->row, n = std::min(kPieceRows * 4, src->rows - std::min(a, src->rows));
    if (src->live) {
      const auto& rec = src->live->recorder();
      for (std::size_t i = a; i < a + n; ++i) {
        if (i) out += ',';
        appendNumber(out, rec.at(i, c));
      }
    } else if (n) {
      const auto page = src->page(a, n, {c});
      for (std::size_t i = 0; i < n; ++i) {
        if (a + i) out += ',';
        appendNumber(out, page->at(i, 0));
      }
    }
    st->row = a + n;
    if (st->row >= src->rows) {
      out += ']';
      st->row = 0;
      ++st->channel;
    }
    return out;
  };
  return r;
}

Response getCompare(ApiServices& svc, RouteContext& ctx) {
  const auto data = compareRuns(svc, ctx);
  // Series on a common time grid (sample-and-hold at the nearest earlier row).
  const auto points = static_cast<std::size_t>(intParam(ctx.query, "max_points", 1000, 2, 20000));
  std::vector<std::string> wanted;
  if (auto c = ctx.query.find("channels"); c != ctx.query.end() && !c->second.empty()) wanted = splitList(c->second);
  double tMax = 0;
  for (const auto& d : data)
    if (d.rows()) tMax = std::max(tMax, d.series().at(d.rows() - 1, 0));
  json grid = json::array();
  for (std::size_t i = 0; i < points; ++i) grid.push_back(tMax * static_cast<double>(i) / static_cast<double>(points - 1));
  json series = {{"t", grid}};
  json runs = json::array();
  for (const auto& d : data) {
    json s = summaryJson(d.record);
    s["metrics"] = d.record.metrics;
    s["params"] = d.record.params;
    s["events"] = d.record.events;
    runs.push_back(s);
    const auto& rec = d.series();
    json cols = json::object();
    for (std::size_t c = 1; c < rec.channelCount(); ++c) {
      const auto& ch = rec.channels()[c];
      const bool take = wanted.empty() ? (ch.group == "q" || ch.group == "q_d" || ch.group == "e" || ch.group == "tau")
                                       : std::find(wanted.begin(), wanted.end(), ch.name) != wanted.end();
      if (!take) continue;
      json col = json::array();
      const double Ts = d.record.Ts > 0 ? d.record.Ts : 1;
      for (std::size_t i = 0; i < points; ++i) {
        const double t = grid[i].get<double>();
        const auto row = static_cast<std::size_t>(std::floor(t / Ts + 1e-9));
        if (row < d.rows() && std::isfinite(rec.at(row, c))) col.push_back(rec.at(row, c));
        else col.push_back(nullptr);
      }
      cols[ch.name] = std::move(col);
    }
    series[std::to_string(d.record.id)] = std::move(cols);
  }
  return jsonResponse(200, {{"runs", runs}, {"series", series}});
}

}  // namespace rl::server
