#include "robustlab/db/credentials.hpp"

#include "robustlab/db/error.hpp"

#include <sodium.h>

#include <array>
#include <mutex>

namespace rl::db {

namespace {

void init() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (sodium_init() < 0) throw DbError("libsodium could not be initialised");
  });
}

// A fixed hash of a random password, for burnPasswordCheck().
const std::string& dummyHash() {
  static const std::string h = hashPassword(randomToken(16));
  return h;
}

}  // namespace

std::string hashPassword(std::string_view password) {
  init();
  std::array<char, crypto_pwhash_STRBYTES> out{};
  if (crypto_pwhash_str_alg(out.data(), password.data(), password.size(), crypto_pwhash_OPSLIMIT_INTERACTIVE,
                            crypto_pwhash_MEMLIMIT_INTERACTIVE, crypto_pwhash_ALG_ARGON2ID13) != 0)
    throw DbError("hashing the password failed (out of memory: Argon2id needs 64 MiB)");
  return std::string(out.data());
}

bool verifyPassword(std::string_view hash, std::string_view password) {
  init();
  if (hash.size() >= crypto_pwhash_STRBYTES) return false;
  std::array<char, crypto_pwhash_STRBYTES> h{};
  hash.copy(h.data(), hash.size());
  return crypto_pwhash_str_verify(h.data(), password.data(), password.size()) == 0;
}

void burnPasswordCheck(std::string_view password) { (void)verifyPassword(dummyHash(), password); }

std::string generatePassword() {
  init();
  static constexpr std::string_view kAlphabet = "abcdefghijkmnopqrstuvwxyzABCDEFGHJKLMNPQRSTUVWXYZ23456789";
  std::string out;
  for (int i = 0; i < 16; ++i)
    out += kAlphabet[randombytes_uniform(static_cast<std::uint32_t>(kAlphabet.size()))];
  return out;
}

std::string randomToken(std::size_t bytes) {
  init();
  std::string raw(bytes, '\0');
  randombytes_buf(raw.data(), raw.size());
  std::string out(sodium_base64_ENCODED_LEN(bytes, sodium_base64_VARIANT_URLSAFE_NO_PADDING), '\0');
  sodium_bin2base64(out.data(), out.size(), reinterpret_cast<const unsigned char*>(raw.data()), raw.size(),
                    sodium_base64_VARIANT_URLSAFE_NO_PADDING);
  sodium_memzero(raw.data(), raw.size());
  out.resize(out.find('\0'));
  return out;
}

std::string secretDigest(std::string_view secret) {
  init();
  std::array<unsigned char, crypto_generichash_BYTES> h{};
  crypto_generichash(h.data(), h.size(), reinterpret_cast<const unsigned char*>(secret.data()), secret.size(), nullptr,
                     0);
  std::string hex(h.size() * 2 + 1, '\0');
  sodium_bin2hex(hex.data(), hex.size(), h.data(), h.size());
  hex.pop_back();
  return hex;
}

std::string passwordProblem(std::string_view password) {
  if (password.size() < 8) return "a password needs at least 8 characters";
  if (password.size() > 1024) return "a password may have at most 1024 bytes";
  for (unsigned char c : password)
    if (c < 0x20 || c == 0x7f) return "a password may not contain control characters (newline, tab, ...)";
  return "";
}

}  // namespace rl::db
