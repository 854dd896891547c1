// Secrets of the accounts (libsodium): passwords hashed with Argon2id
// (crypto_pwhash_str, libsodium's "interactive" cost: 2 passes over 64 MiB),
// random session ids and API tokens, and the digests under which those are
// stored (BLAKE2b, crypto_generichash) so that a copy of the database holds no
// usable session or token.
#pragma once

#include <string>
#include <string_view>

namespace rl::db {

// "$argon2id$v=19$m=65536,t=2,p=1$…" (salted; a new salt each call). Throws DbError
// when libsodium cannot allocate the memory the hash needs.
std::string hashPassword(std::string_view password);
// Constant-time check of `password` against a hash from hashPassword().
bool verifyPassword(std::string_view hash, std::string_view password);
// Spends the time of one verification without a real hash (for unknown user
// names, so that the answer's timing does not tell which names exist).
void burnPasswordCheck(std::string_view password);

// A password for people to type: 16 characters from an alphabet without
// look-alikes (no 0/O, 1/l/I), ~90 bits.
std::string generatePassword();
// `bytes` random bytes as URL-safe base64 without padding.
std::string randomToken(std::size_t bytes = 32);
// The stored form of a session id or token: hex BLAKE2b-256.
std::string secretDigest(std::string_view secret);

// What a password must be ("" when acceptable, else the reason).
std::string passwordProblem(std::string_view password);

}  // namespace rl::db
