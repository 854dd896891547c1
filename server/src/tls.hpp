// TLS for labd (`--tls-cert F --tls-key F`): the server's OpenSSL context
// (TLS 1.2+, the certificate chain and key from PEM files), shared by every
// connection's beast::ssl_stream. Private to server/src.
#pragma once

#include <boost/asio/ssl/context.hpp>

#include <memory>
#include <string>

namespace rl::server {

// Throws std::invalid_argument naming the file and OpenSSL's reason.
std::shared_ptr<boost::asio::ssl::context> makeTlsContext(const std::string& certFile, const std::string& keyFile);

}  // namespace rl::server
