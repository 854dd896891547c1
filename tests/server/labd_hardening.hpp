// Shared by the labd hardening tests (test_labd_hardening*.cpp): start a run,
// wait until it is stored, read a raw HTTP answer.
#pragma once

#include "labd_client.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <string>
#include <thread>

namespace labd_test {

inline const std::string kWsHeaders =
    "Upgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Version: 13\r\n"
    "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n";

inline long long startRun(unsigned short port, json body) {
  if (!body.contains("scenario")) body["scenario"] = "ch2-regulation";
  const auto r = post(port, "/api/runs", body);
  EXPECT_EQ(r.status, 201) << r.body;
  return r.j().value("id", 0LL);
}

inline json waitStored(unsigned short port, long long id, double seconds = 30) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  json j;
  while (std::chrono::steady_clock::now() < deadline) {
    j = get(port, "/api/runs/" + std::to_string(id)).j();
    if (j.value("stored", false)) return j;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return j;
}

// The status line's code of a raw answer ("HTTP/1.1 404 Not Found" → 404), 0 if none.
inline int statusOf(const std::string& answer) {
  if (answer.rfind("HTTP/1.1 ", 0) != 0 || answer.size() < 12) return 0;
  return std::atoi(answer.substr(9, 3).c_str());
}

// The body of a raw answer parsed as JSON (discarded when it is not JSON).
inline json bodyOf(const std::string& answer) {
  const auto at = answer.find("\r\n\r\n");
  if (at == std::string::npos) return json(json::value_t::discarded);
  return json::parse(answer.substr(at + 4), nullptr, false);
}

}  // namespace labd_test
