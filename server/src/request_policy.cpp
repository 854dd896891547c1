#include "robustlab/server/request_policy.hpp"

#include "handler_util.hpp"

#include <boost/asio/ip/address.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <set>

namespace rl::server {

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Printable for an error message: control and non-ASCII bytes as \xNN.
std::string printable(const std::string& s) {
  std::string out;
  for (unsigned char c : s.substr(0, 200)) {
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      static const char* hex = "0123456789abcdef";
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

struct HostPort {
  std::string name;  // lower case; IPv6 without brackets
  std::optional<unsigned> port;
  bool ipv6 = false;
};

std::optional<HostPort> parseHost(const std::string& text) {
  HostPort h;
  std::string rest;
  if (!text.empty() && text.front() == '[') {
    const auto close = text.find(']');
    if (close == std::string::npos) return std::nullopt;
    h.name = lower(text.substr(1, close - 1));
    h.ipv6 = true;
    rest = text.substr(close + 1);
    if (!rest.empty() && rest.front() != ':') return std::nullopt;
  } else {
    const auto colon = text.rfind(':');
    h.name = lower(text.substr(0, colon));
    if (colon != std::string::npos) rest = text.substr(colon);
  }
  if (h.name.empty()) return std::nullopt;
  for (unsigned char c : h.name)
    if (!(std::isalnum(c) || c == '.' || c == '-' || c == '_' || (h.ipv6 && c == ':'))) return std::nullopt;
  if (!rest.empty()) {
    const std::string digits = rest.substr(1);
    if (digits.empty() || digits.size() > 5 || !std::all_of(digits.begin(), digits.end(), ::isdigit)) return std::nullopt;
    h.port = static_cast<unsigned>(std::stoul(digits));
    if (*h.port > 65535) return std::nullopt;
  }
  return h;
}

std::optional<boost::asio::ip::address> ipOf(const std::string& name) {
  boost::system::error_code ec;
  auto a = boost::asio::ip::make_address(name, ec);
  if (ec) return std::nullopt;
  return a;
}

bool isWildcard(const std::string& bind) {
  const auto a = ipOf(bind);
  return a && a->is_unspecified();
}

std::string allowedHostsText(const RequestPolicy& p) {
  std::string out = "localhost, 127.0.0.1, [::1]";
  if (isWildcard(p.bind)) out += ", any IP address of this machine";
  else if (p.bind != "127.0.0.1" && p.bind != "::1") out += ", " + p.bind;
  for (const auto& h : p.allowedHosts) out += ", " + h;
  return out + " (port " + std::to_string(p.port) + ")";
}

Response refuse(int status, const std::string& code, const std::string& detail) {
  return errorResponse(status, code, detail);
}

bool stateChanging(const std::string& method) { return method != "GET" && method != "HEAD"; }

// "application/json" or "application/json; charset=utf-8" (any case, spaces).
bool isJsonType(const std::string& contentType) {
  std::string t = lower(contentType);
  const auto semi = t.find(';');
  std::string media = t.substr(0, semi);
  media.erase(std::remove_if(media.begin(), media.end(), ::isspace), media.end());
  if (media != "application/json") return false;
  if (semi == std::string::npos) return true;
  std::string params = t.substr(semi + 1);
  params.erase(std::remove_if(params.begin(), params.end(), ::isspace), params.end());
  return params.empty() || params == "charset=utf-8";
}

bool originAllowed(const std::string& origin, const std::string& host, const RequestPolicy& p) {
  for (const auto& o : p.allowedOrigins)
    if (o == "*" || lower(o) == lower(origin)) return true;
  if (host.empty()) return false;
  const std::string o = lower(origin);
  return o == "http://" + lower(host) || o == "https://" + lower(host);
}

std::optional<Response> checkOrigin(const Request& req, const RequestPolicy& p, const char* what) {
  const auto& origin = req.header("origin");
  if (req.headers.count("origin")) {
    if (!originAllowed(origin, req.header("host"), p))
      return refuse(403, "forbidden",
                    std::string(what) + " from origin '" + printable(origin) +
                        "' is refused: labd accepts them only from its own pages (or an origin given with --allow-origin)");
    return std::nullopt;
  }
  const std::string site = lower(req.header("sec-fetch-site"));
  if (!site.empty() && site != "same-origin" && site != "none")
    return refuse(403, "forbidden",
                  std::string(what) + " from another site (Sec-Fetch-Site: " + printable(site) +
                      ") is refused: labd accepts them only from its own pages");
  return std::nullopt;
}

std::optional<Response> checkHost(const Request& req, const RequestPolicy& p) {
  if (!req.headers.count("host")) return std::nullopt;  // HTTP/1.0 clients; browsers always send Host
  const auto& host = req.header("host");
  if (!hostAllowed(host, p))
    return refuse(403, "forbidden",
                  "Host '" + printable(host) + "' is not this server's name; allowed: " + allowedHostsText(p) +
                      "; a name that reaches labd through DNS or a proxy must be given with --allow-host NAME");
  return std::nullopt;
}

// SAX pass over a JSON text: records the first key repeated within an object.
class DuplicateFinder : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::optional<std::string> duplicate;
  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override {
    keys_.emplace_back();
    return true;
  }
  bool key(string_t& k) override {
    if (!keys_.back().insert(k).second) {
      duplicate = k;
      return false;
    }
    return true;
  }
  bool end_object() override {
    keys_.pop_back();
    return true;
  }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception&) override { return false; }

 private:
  std::vector<std::set<std::string>> keys_;
};

}  // namespace

bool hostAllowed(const std::string& text, const RequestPolicy& p) {
  const auto h = parseHost(text);
  if (!h) return false;
  for (const auto& entry : p.allowedHosts) {
    const auto e = parseHost(entry);
    if (e && e->name == h->name && (!e->port || e->port == h->port)) return true;
  }
  // Loopback names cannot be rebound by another site: any port (a local proxy
  // such as the dashboard's dev server forwards its own).
  if (h->name == "localhost" || (h->name.size() > 10 && h->name.ends_with(".localhost"))) return true;
  const auto ip = ipOf(h->name);
  if (!ip || (ip->is_v6() != h->ipv6)) return false;
  if (ip->is_loopback()) return true;
  if (h->port && p.port && *h->port != p.port) return false;
  const auto bound = ipOf(p.bind);
  if (!bound) return false;
  if (bound->is_unspecified()) return !ip->is_unspecified();
  return *ip == *bound;
}

std::optional<std::string> duplicateKey(const std::string& text) {
  DuplicateFinder finder;
  nlohmann::json::sax_parse(text, &finder, nlohmann::json::input_format_t::json, true);
  return finder.duplicate;
}

std::optional<Response> checkRequest(const Request& req, const RequestPolicy& p) {
  if (!p.enforce) return std::nullopt;
  if (auto r = checkHost(req, p)) return r;
  if (!stateChanging(req.method)) return std::nullopt;
  if (auto r = checkOrigin(req, p, (req.method + " requests").c_str())) return r;
  const bool typed = req.headers.count("content-type") > 0;
  if ((typed || !req.body.empty()) && !isJsonType(req.header("content-type")))
    return refuse(415, "unsupported_media_type",
                  "a " + req.method + " request must send its body as Content-Type: application/json, not '" +
                      printable(typed ? req.header("content-type") : std::string("(none)")) + "'");
  if (!req.body.empty())
    if (auto key = duplicateKey(req.body))
      return refuse(400, "bad_json", "the key '" + printable(*key) +
                                         "' appears twice in one object of the request body; give each key once");
  return std::nullopt;
}

std::optional<Response> checkUpgrade(const Request& req, const RequestPolicy& p) {
  if (!p.enforce) return std::nullopt;
  if (auto r = checkHost(req, p)) return r;
  if (auto r = checkOrigin(req, p, "WebSocket connections")) {
    r->body = errorResponse(403, "forbidden",
                            "WebSocket origin '" + printable(req.header("origin")) +
                                "' is not allowed; labd streams only to its own pages (start labd with --allow-origin " +
                                printable(req.header("origin")) + " to allow it)")
                  .body;
    return r;
  }
  return std::nullopt;
}

const std::vector<std::pair<std::string, std::string>>& securityHeaders() {
  static const std::vector<std::pair<std::string, std::string>> headers = {
      {"Content-Security-Policy",
       "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; "
       "font-src 'self' data:; connect-src 'self'; worker-src 'self' blob:; object-src 'none'; base-uri 'self'; "
       "form-action 'self'; frame-ancestors 'none'"},
      {"X-Frame-Options", "DENY"},
      {"X-Content-Type-Options", "nosniff"},
      {"Referrer-Policy", "no-referrer"},
      {"Cross-Origin-Resource-Policy", "same-origin"},
  };
  return headers;
}

}  // namespace rl::server
