#include "tls.hpp"

#include <filesystem>
#include <stdexcept>

namespace rl::server {

namespace ssl = boost::asio::ssl;

std::shared_ptr<ssl::context> makeTlsContext(const std::string& certFile, const std::string& keyFile) {
  for (const auto& [what, f] : {std::pair{"--tls-cert", certFile}, std::pair{"--tls-key", keyFile}})
    if (!std::filesystem::is_regular_file(f))
      throw std::invalid_argument(std::string(what) + " '" + f + "' is not a readable file");
  auto ctx = std::make_shared<ssl::context>(ssl::context::tls_server);
  ctx->set_options(ssl::context::default_workarounds | ssl::context::no_sslv2 | ssl::context::no_sslv3 |
                   ssl::context::no_tlsv1 | ssl::context::no_tlsv1_1 | ssl::context::single_dh_use);
  boost::system::error_code ec;
  ctx->use_certificate_chain_file(certFile, ec);
  if (ec) throw std::invalid_argument("--tls-cert '" + certFile + "': " + ec.message() + " (expected a PEM certificate chain)");
  ctx->use_private_key_file(keyFile, ssl::context::pem, ec);
  if (ec) throw std::invalid_argument("--tls-key '" + keyFile + "': " + ec.message() + " (expected a PEM private key)");
  if (SSL_CTX_check_private_key(ctx->native_handle()) != 1)
    throw std::invalid_argument("--tls-key '" + keyFile + "' does not match the certificate in '" + certFile + "'");
  return ctx;
}

}  // namespace rl::server
