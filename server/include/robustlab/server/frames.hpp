// WebSocket frames of a run stream (docs/api.md, "WebSocket").
#pragma once

#include "robustlab/lab/recorder.hpp"

#include <nlohmann/json.hpp>

#include <memory>
#include <string>

namespace rl::server {

// {"type":"samples","first":F,"count":N,"stride":S,"decimated":D,"data":[[ch0...],[ch1...],...]}
// over rows first, first + stride, … < last; non-finite values are written as null.
std::string samplesFrame(const lab::Recorder& rec, std::size_t first, std::size_t last, std::size_t stride,
                         bool decimated);

// Appends the shortest round-trip form of v (or null when not finite).
void appendNumber(std::string& out, double v);

// Compact JSON text; strings that are not valid UTF-8 get U+FFFD, never an exception.
std::string dumpJson(const nlohmann::json& j);

nlohmann::json channelsJson(const std::vector<lab::Channel>& channels);

// A frame ready to be queued to any number of subscribers.
inline std::shared_ptr<const std::string> frameOf(const nlohmann::json& j) {
  return std::make_shared<const std::string>(dumpJson(j));
}

}  // namespace rl::server
