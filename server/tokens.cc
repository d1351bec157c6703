#include "server/tokens.h"

#include <openssl/evp.h>
#include <sys/random.h>

#include <cassert>
#include <cerrno>
#include <stdexcept>
#include <vector>

namespace tabula::server {
namespace {

std::string to_hex(const unsigned char* data, std::size_t size) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(size * 2);
  for (std::size_t i = 0; i < size; ++i) {
    hex += kDigits[data[i] >> 4];
    hex += kDigits[data[i] & 0xF];
  }
  return hex;
}

}  // namespace

std::string random_hex(std::size_t bytes) {
  std::vector<unsigned char> buffer(bytes);
  std::size_t filled = 0;
  while (filled < bytes) {
    // getrandom blocks only until the kernel pool is first initialised; it may
    // return fewer bytes than asked or be interrupted by a signal.
    const ssize_t got = getrandom(buffer.data() + filled, bytes - filled, 0);
    if (got < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error("getrandom failed");
    }
    filled += static_cast<std::size_t>(got);
  }
  return to_hex(buffer.data(), buffer.size());
}

std::string random_id(char prefix) {
  // Built with += rather than prefix + random_hex(8): GCC 12 warns falsely
  // (-Wrestrict, its bug 105329) on a literal plus a temporary string.
  std::string id(1, prefix);
  id += random_hex(8);
  return id;
}

std::string new_token() {
  return random_hex(32);
}

std::string sha256_hex(std::string_view text) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int length = 0;
  const int ok = EVP_Digest(text.data(), text.size(), digest, &length, EVP_sha256(), nullptr);
  assert(ok == 1);
  (void)ok;
  return to_hex(digest, length);
}

}  // namespace tabula::server
