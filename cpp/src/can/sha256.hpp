#pragma once
// SHA-256 of a byte string, as lowercase hex: the identity of a plan file in the history
// (Python's hashlib.sha256(data).hexdigest() gives the same text). OpenSSL's libcrypto computes
// it (Debian's libssl-dev to build; its libssl3 is on every Debian system that has Python).

#include <openssl/evp.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace serpentine::can {

inline std::string sha256_hex(std::string_view data) {
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  if (EVP_Digest(data.data(), data.size(), digest, &size, EVP_sha256(), nullptr) != 1)
    throw std::runtime_error("OpenSSL could not compute a SHA-256");
  static constexpr char hex[] = "0123456789abcdef";
  std::string out;
  out.reserve(2 * size);
  for (unsigned int i = 0; i < size; ++i) {
    out += hex[digest[i] >> 4];
    out += hex[digest[i] & 0xF];
  }
  return out;
}

}  // namespace serpentine::can
