#include "robustlab/server/frames.hpp"

#include <charconv>
#include <cmath>

namespace rl::server {

void appendNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

std::string samplesFrame(const lab::Recorder& rec, std::size_t first, std::size_t last, std::size_t stride,
                         bool decimated) {
  if (stride == 0) stride = 1;
  const std::size_t count = last > first ? (last - first + stride - 1) / stride : 0;
  std::string out;
  out.reserve(96 + count * rec.channelCount() * 12);
  out += R"({"type":"samples","first":)";
  out += std::to_string(first);
  out += R"(,"count":)";
  out += std::to_string(count);
  out += R"(,"stride":)";
  out += std::to_string(stride);
  out += decimated ? R"(,"decimated":true,"data":[)" : R"(,"decimated":false,"data":[)";
  for (std::size_t c = 0; c < rec.channelCount(); ++c) {
    out += c ? ",[" : "[";
    for (std::size_t r = first, i = 0; r < last; r += stride, ++i) {
      if (i) out += ',';
      appendNumber(out, rec.at(r, c));
    }
    out += ']';
  }
  out += "]}";
  return out;
}

std::string dumpJson(const nlohmann::json& j) {
  return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

nlohmann::json channelsJson(const std::vector<lab::Channel>& channels) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& c : channels)
    out.push_back({{"name", c.name}, {"unit", c.unit}, {"group", c.group}, {"joint", c.joint},
                   {"description", c.description}});
  return out;
}

}  // namespace rl::server
