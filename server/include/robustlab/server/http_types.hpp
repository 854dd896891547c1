// A request and a response as the API sees them, independent of the transport.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rl::server {

struct Request {
  std::string method;  // "GET", "POST", … (HEAD arrives as GET)
  std::string target;  // path and query, as sent
  std::string body;
  // Header fields with lower-case names ("origin", "host", "content-type",
  // "cookie", "authorization", "sec-fetch-site", …); a repeated field keeps the last.
  std::map<std::string, std::string> headers;
  std::string remote;  // the peer's address ("127.0.0.1"); empty when unknown
  bool tls = false;    // arrived over HTTPS

  // The header's value, or "" when absent.
  const std::string& header(const std::string& lowerName) const {
    static const std::string none;
    auto it = headers.find(lowerName);
    return it == headers.end() ? none : it->second;
  }
};

struct Response {
  int status = 200;
  std::string contentType = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  // A body produced in pieces (exports of long runs): called again and again on
  // a worker thread, it returns the next piece, or nullopt at the end. The
  // transport sends them as they come (chunked transfer encoding) and asks for
  // the next one only once the previous one is written, so memory stays
  // bounded. When set, `body` is ignored. May throw: the transfer is then cut.
  std::function<std::optional<std::string>()> stream;
};

using Query = std::map<std::string, std::string>;

// Splits "/a/b?x=1&y=2" into its decoded path and query; nullopt on bad escapes.
std::optional<std::pair<std::string, Query>> splitTarget(const std::string& target);

// "/a//b/" → {"a", "b"}.
std::vector<std::string> splitPath(const std::string& path);

}  // namespace rl::server
