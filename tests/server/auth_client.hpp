// Test helpers for the accounts: HTTP requests with headers (cookie, bearer
// token, origin) and the Set-Cookie answers, sign-in, and users made directly
// in a database before labd starts.
#pragma once

#include "labd_client.hpp"

#include "robustlab/db/accounts.hpp"

#include <map>
#include <optional>

namespace labd_test {

struct AuthReply {
  int status = 0;
  std::string body;
  std::vector<std::string> setCookies;
  std::map<std::string, std::string> headers;  // lower-case names (last wins)
  json j() const { return json::parse(body, nullptr, false); }
  std::string error() const {
    auto v = j();
    return v.is_object() && v.contains("error") && v["error"].is_string() ? v["error"].get<std::string>() : "";
  }
};

// Who is asking: a session cookie, a bearer token, or nobody.
struct Creds {
  std::string cookie;  // "rl_session=..."
  std::string bearer{};
};

inline AuthReply send(unsigned short port, const std::string& method, const std::string& target, const Creds& c = {},
                      const std::string& body = "", std::map<std::string, std::string> extra = {}) {
  net::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.expires_after(std::chrono::seconds(30));
  stream.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
  http::request<http::string_body> req{http::string_to_verb(method), target, 11};
  req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  if (!c.cookie.empty()) req.set(http::field::cookie, c.cookie);
  if (!c.bearer.empty()) req.set(http::field::authorization, "Bearer " + c.bearer);
  if (!body.empty()) {
    req.set(http::field::content_type, "application/json");
    req.body() = body;
  }
  for (auto& [k, v] : extra) req.set(k, v);
  req.prepare_payload();
  http::write(stream, req);
  beast::flat_buffer buf;
  http::response_parser<http::string_body> parser;
  parser.body_limit(1ull << 30);
  http::read(stream, buf, parser);
  auto res = parser.release();
  AuthReply out;
  out.status = static_cast<int>(res.result_int());
  out.body = res.body();
  for (const auto& f : res) {
    std::string name(f.name_string());
    for (auto& ch : name) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    if (name == "set-cookie") out.setCookies.emplace_back(f.value());
    out.headers[name] = std::string(f.value());
  }
  beast::error_code ec;
  stream.socket().shutdown(tcp::socket::shutdown_both, ec);
  return out;
}

// POST /api/login; the "rl_session=..." pair of the answer's cookie, or "" on failure.
inline std::string signIn(unsigned short port, const std::string& user, const std::string& password,
                          AuthReply* reply = nullptr) {
  auto r = send(port, "POST", "/api/login", {}, json{{"user", user}, {"password", password}}.dump());
  if (reply) *reply = r;
  if (r.status != 200) return "";
  for (const auto& c : r.setCookies)
    if (c.rfind("rl_session=", 0) == 0) return c.substr(0, c.find(';'));
  return "";
}

// Users made in the database before labd opens it.
inline void makeUsers(const std::filesystem::path& db,
                      const std::vector<std::tuple<std::string, rl::db::Role, std::string>>& users,
                      const std::string& password = "password-123") {
  rl::db::Database d(db);
  rl::db::Accounts acc(d);
  for (const auto& [name, role, cls] : users) acc.addUser({name, "", role, cls}, password);
}

// A WebSocket upgrade with credentials: the HTTP status of the handshake's
// answer (101 when accepted). The handshake is sent as plain HTTP and the
// answer read as such: Beast's websocket handshake leaves its response at 200
// when the server declines.
inline int upgradeStatus(unsigned short port, const std::string& target, const Creds& c = {}) {
  net::io_context ioc;
  beast::tcp_stream stream(ioc);
  stream.expires_after(std::chrono::seconds(20));
  stream.connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
  http::request<http::empty_body> req{http::verb::get, target, 11};
  req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  req.set(http::field::connection, "Upgrade");
  req.set(http::field::upgrade, "websocket");
  req.set(http::field::sec_websocket_version, "13");
  req.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
  if (!c.cookie.empty()) req.set(http::field::cookie, c.cookie);
  if (!c.bearer.empty()) req.set(http::field::authorization, "Bearer " + c.bearer);
  http::write(stream, req);
  beast::flat_buffer buf;
  http::response_parser<http::string_body> parser;
  beast::error_code ec;
  http::read_header(stream, buf, parser, ec);
  if (ec) return -1;
  const int status = static_cast<int>(parser.get().result_int());
  stream.socket().shutdown(tcp::socket::shutdown_both, ec);
  return status;
}

}  // namespace labd_test
