#pragma once
// A fast non-cryptographic 64-bit hash for content checksums (FNV-style mixing of 8-byte words).
#include <cstdint>
#include <string>
#include <string_view>

namespace jr {

class Hasher {
 public:
  void Update(std::string_view data);
  void Update(const void* data, size_t n) {
    Update(std::string_view(static_cast<const char*>(data), n));
  }
  uint64_t Digest() const;
  std::string HexDigest() const;

 private:
  uint64_t h_ = 0xcbf29ce484222325ULL;
  uint64_t len_ = 0;
};

std::string HashHex(std::string_view data);

}  // namespace jr
