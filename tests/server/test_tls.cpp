// labd over TLS (`--tls-cert F --tls-key F`): a self-signed certificate made at
// test time with the openssl command line, then HTTPS and WSS with Beast's SSL
// streams and the certificate as the only trusted root: the health check, a
// sign-in whose cookie is Secure, a run streamed over WSS with that cookie,
// and plain HTTP to the TLS port refused.
#include "auth_client.hpp"

#include <boost/asio/ssl.hpp>
#include <boost/beast/ssl.hpp>

#include <gtest/gtest.h>

#include <cstdlib>

using namespace labd_test;
using rl::db::Role;
namespace ssl = boost::asio::ssl;

namespace {

struct Cert {
  std::filesystem::path dir, cert, key;
  Cert() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "rl-tls-XXXXXX").string();
    dir = mkdtemp(tmpl.data());
    cert = dir / "cert.pem";
    key = dir / "key.pem";
    const std::string cmd = "openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -days 2 "
                            "-subj /CN=127.0.0.1 -addext subjectAltName=IP:127.0.0.1 -keyout " +
                            key.string() + " -out " + cert.string() + " >/dev/null 2>&1";
    ok = std::system(cmd.c_str()) == 0 && std::filesystem::exists(cert);
  }
  ~Cert() { std::filesystem::remove_all(dir); }
  bool ok = false;
};

struct Tls {
  net::io_context ioc;
  ssl::context ctx;
  beast::ssl_stream<beast::tcp_stream> stream;
  static ssl::context trusting(const std::filesystem::path& ca) {
    ssl::context c{ssl::context::tls_client};
    c.load_verify_file(ca.string());
    c.set_verify_mode(ssl::verify_peer);
    return c;
  }
  Tls(unsigned short port, const std::filesystem::path& ca) : ctx(trusting(ca)), stream(ioc, ctx) {
    stream.set_verify_callback(ssl::host_name_verification("127.0.0.1"));
    beast::get_lowest_layer(stream).expires_after(std::chrono::seconds(20));
    beast::get_lowest_layer(stream).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    stream.handshake(ssl::stream_base::client);
  }
};

AuthReply httpsRequest(unsigned short port, const std::filesystem::path& ca, http::verb method, const std::string& target,
                       const std::string& body = "", const std::string& cookie = "") {
  Tls t(port, ca);
  http::request<http::string_body> req{method, target, 11};
  req.set(http::field::host, "127.0.0.1:" + std::to_string(port));
  if (!cookie.empty()) req.set(http::field::cookie, cookie);
  if (!body.empty()) {
    req.set(http::field::content_type, "application/json");
    req.body() = body;
  }
  req.prepare_payload();
  http::write(t.stream, req);
  beast::flat_buffer buf;
  http::response<http::string_body> res;
  http::read(t.stream, buf, res);
  AuthReply out;
  out.status = static_cast<int>(res.result_int());
  out.body = res.body();
  for (const auto& f : res)
    if (beast::iequals(f.name_string(), "set-cookie")) out.setCookies.emplace_back(f.value());
  beast::error_code ec;
  t.stream.shutdown(ec);
  return out;
}

// labd with TLS: its printed URL says https.
std::unique_ptr<Labd> startTls(const std::filesystem::path& db, const Cert& c) {
  return std::make_unique<Labd>(db, std::vector<std::string>{"--tls-cert", c.cert.string(), "--tls-key", c.key.string()});
}

TEST(Tls, HttpsAndWssWithASelfSignedCertificate) {
  Cert c;
  ASSERT_TRUE(c.ok) << "openssl could not make a certificate";
  const auto db = tempDb("tls");
  makeUsers(db, {{"alice", Role::student, "c1"}});
  auto labd = startTls(db, c);
  const unsigned short port = labd->port();

  auto health = httpsRequest(port, c.cert, http::verb::get, "/api/health");
  EXPECT_EQ(health.status, 200) << health.body;
  auto login = httpsRequest(port, c.cert, http::verb::post, "/api/login",
                            json{{"user", "alice"}, {"password", "password-123"}}.dump());
  ASSERT_EQ(login.status, 200) << login.body;
  ASSERT_EQ(login.setCookies.size(), 1u);
  EXPECT_NE(login.setCookies[0].find("; Secure"), std::string::npos) << "Secure under TLS: " << login.setCookies[0];
  const std::string cookie = login.setCookies[0].substr(0, login.setCookies[0].find(';'));
  auto me = httpsRequest(port, c.cert, http::verb::get, "/api/me", "", cookie);
  EXPECT_EQ(me.j()["tls"], true);
  EXPECT_EQ(me.j()["user"]["name"], "alice");
  auto run = httpsRequest(port, c.cert, http::verb::post, "/api/runs",
                          json{{"scenario", "ch2-regulation"}, {"duration", 0.5}}.dump(), cookie);
  ASSERT_EQ(run.status, 201) << run.body;
  const long long id = run.j()["id"];

  // WSS with the same cookie: the whole stream, header to metrics.
  {
    Tls t(port, c.cert);
    websocket::stream<beast::ssl_stream<beast::tcp_stream>> ws(std::move(t.stream));
    ws.set_option(websocket::stream_base::decorator([&](websocket::request_type& r) { r.set(http::field::cookie, cookie); }));
    ws.handshake("127.0.0.1:" + std::to_string(port), "/ws/runs/" + std::to_string(id));
    beast::get_lowest_layer(ws).expires_after(std::chrono::seconds(60));
    std::vector<std::string> types;
    for (;;) {
      beast::flat_buffer buf;
      beast::error_code ec;
      ws.read(buf, ec);
      if (ec) break;
      auto f = json::parse(beast::buffers_to_string(buf.data()), nullptr, false);
      types.push_back(f.value("type", ""));
    }
    ASSERT_FALSE(types.empty());
    EXPECT_EQ(types.front(), "header");
    EXPECT_EQ(types.back(), "metrics");
  }
  // Without the cookie the upgrade is refused (before any upgrade): the answer is
  // read as HTTP (Beast's client handshake reports only "declined").
  {
    Tls t(port, c.cert);
    http::request<http::empty_body> up{http::verb::get, "/ws/runs/" + std::to_string(id), 11};
    up.set(http::field::host, "127.0.0.1:" + std::to_string(port));
    up.set(http::field::connection, "Upgrade");
    up.set(http::field::upgrade, "websocket");
    up.set(http::field::sec_websocket_version, "13");
    up.set(http::field::sec_websocket_key, "dGhlIHNhbXBsZSBub25jZQ==");
    http::write(t.stream, up);
    beast::flat_buffer buf;
    http::response<http::string_body> res;
    beast::error_code ec;
    http::read(t.stream, buf, res, ec);
    EXPECT_FALSE(ec) << ec.message();
    EXPECT_EQ(res.result_int(), 401u) << res.body();
    EXPECT_NE(res.body().find("unauthorized"), std::string::npos) << res.body();
  }
  // Plain HTTP to the TLS port gets no HTTP answer.
  const std::string plain = rawExchange(port, "GET /api/health HTTP/1.1\r\nHost: x\r\n\r\n");
  EXPECT_EQ(plain.find("HTTP/1.1 200"), std::string::npos) << plain.substr(0, 100);
  EXPECT_TRUE(labd->alive());
  // A client that does not trust the certificate fails the handshake.
  {
    net::io_context ioc;
    ssl::context ctx{ssl::context::tls_client};
    ctx.set_default_verify_paths();
    ctx.set_verify_mode(ssl::verify_peer);
    beast::ssl_stream<beast::tcp_stream> s(ioc, ctx);
    beast::get_lowest_layer(s).expires_after(std::chrono::seconds(10));
    beast::get_lowest_layer(s).connect(tcp::endpoint(net::ip::make_address("127.0.0.1"), port));
    beast::error_code ec;
    s.handshake(ssl::stream_base::client, ec);
    EXPECT_TRUE(ec) << "an untrusted self-signed certificate was accepted";
  }
  EXPECT_TRUE(labd->alive());
}

TEST(Tls, MissingOrBadCertificateIsAClearStartupError) {
  Cert c;
  ASSERT_TRUE(c.ok);
  const auto db = tempDb("tls-bad");
  int status = std::system((std::string(LABD_PATH) + " --port 0 --db " + db.string() + " --tls-cert /nonexistent.pem --tls-key " +
                            c.key.string() + " >/dev/null 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  status = std::system((std::string(LABD_PATH) + " --port 0 --db " + db.string() + " --tls-cert " + c.cert.string() +
                        " >/dev/null 2>&1").c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2) << "--tls-cert without --tls-key";
}

}  // namespace
