// Cross-site protection of labd, applied to every request before routing
// (Api::handle) and to every WebSocket upgrade (the transport), whatever the
// route — so that no web page a lab user visits can drive labd:
//
//   Host       — only names that are this server's: localhost names and
//                loopback addresses (any port: they cannot be rebound), the
//                bound address (any IP literal when bound to a wildcard) with
//                our port, --allow-host names. Refuses DNS rebinding
//                (Host: evil.example).
//   Origin     — a state-changing request (any method but GET/HEAD) and a
//                WebSocket upgrade carrying an Origin must come from the
//                server's own origin or an --allow-origin one; without an
//                Origin (curl, scripts) Sec-Fetch-Site, if sent, must be
//                same-origin or none.
//   Content    — a state-changing request's body must be application/json
//                (HTML forms and no-cors fetches cannot send it), and its
//                objects may not repeat a key.
//
// Every response also carries securityHeaders(): a Content-Security-Policy
// with frame-ancestors 'none' (no framing of Start or E-stop), nosniff and a
// referrer policy.
#pragma once

#include "robustlab/server/http_types.hpp"

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace rl::server {

struct RequestPolicy {
  bool enforce = false;                     // set by the transport once it listens
  std::string bind = "127.0.0.1";           // the address labd listens on
  unsigned short port = 0;                  // the port labd listens on
  std::vector<std::string> allowedHosts;    // --allow-host: "name" (any port) or "name:port"
  std::vector<std::string> allowedOrigins;  // --allow-origin: "scheme://host[:port]", or "*"
};

// nullopt when the request may go on; otherwise the refusal (403 forbidden,
// 415 unsupported_media_type, 400 bad_json).
std::optional<Response> checkRequest(const Request& req, const RequestPolicy& policy);
// The checks of a WebSocket upgrade: Host and Origin.
std::optional<Response> checkUpgrade(const Request& req, const RequestPolicy& policy);

// Whether `host` (a Host header: "name", "name:port", "[v6]:port") is this server's.
bool hostAllowed(const std::string& host, const RequestPolicy& policy);

// The first key repeated within one object of a JSON text, if any (nullopt too
// when the text is not JSON: the handler reports that).
std::optional<std::string> duplicateKey(const std::string& json);

// The headers every response carries.
const std::vector<std::pair<std::string, std::string>>& securityHeaders();

}  // namespace rl::server
