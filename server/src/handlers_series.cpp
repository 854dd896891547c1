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
  std::string out = "{\"channels\":" + json(names).dump() + ",\"data\":[";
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

Response getRunCsv(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  auto d = runData(svc, id, true);
  std::ostringstream os;
  lab::writeCsv(d.series(), os, 0, d.rows());
  Response r;
  r.contentType = "text/csv; charset=utf-8";
  r.body = os.str();
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"run-" + std::to_string(id) + ".csv\"");
  return r;
}

Response getRunJson(ApiServices& svc, RouteContext& ctx) {
  const long long id = ctx.idParam();
  auto d = runData(svc, id, true);
  const auto& rec = d.series();
  std::string out = "{\"run\":" + detailJson(d.record).dump(-1, ' ', false, json::error_handler_t::replace);
  out += ",\"channels\":" + channelsJson(rec.channels()).dump() + ",\"data\":[";
  for (std::size_t c = 0; c < rec.channelCount(); ++c) {
    out += c ? ",[" : "[";
    for (std::size_t r = 0; r < d.rows(); ++r) {
      if (r) out += ',';
      appendNumber(out, rec.at(r, c));
    }
    out += ']';
  }
  out += "]}";
  Response r;
  r.body = std::move(out);
  r.headers.emplace_back("Content-Disposition", "attachment; filename=\"run-" + std::to_string(id) + ".json\"");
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
