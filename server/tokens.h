// Secrets for resume tokens: random bytes from the kernel's CSPRNG (getrandom(2))
// and their SHA-256 digest, which is all the server ever stores. A token is 256
// random bits (the issue asks for at least 128), sent to its owner once in
// `welcome` and never written to a log or a table.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace tabula::server {

// `bytes` random bytes from getrandom(2), as lower-case hex (2 characters a byte).
std::string random_hex(std::size_t bytes);

// An id: `prefix` and 8 random bytes in hex ("p" players, "b" bots, "a" admins).
std::string random_id(char prefix);

// A new resume token: 32 random bytes in hex.
std::string new_token();

// SHA-256 of `text`, lower-case hex (64 characters).
std::string sha256_hex(std::string_view text);

}  // namespace tabula::server
