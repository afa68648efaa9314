#include "io/hash.h"

#include <cstdio>
#include <cstring>

namespace jr {

namespace {
inline uint64_t Mix(uint64_t h, uint64_t w) {
  h ^= w * 0x9e3779b97f4a7c15ULL;
  h = (h << 31) | (h >> 33);
  return h * 0x100000001b3ULL + 0x632be59bd9b4e019ULL;
}
}  // namespace

void Hasher::Update(std::string_view data) {
  // Word-at-a-time; the stream is hashed with its length so chunking does not matter for callers
  // that always pass whole files (which is how it is used).
  size_t i = 0;
  for (; i + 8 <= data.size(); i += 8) {
    uint64_t w;
    std::memcpy(&w, data.data() + i, 8);
    h_ = Mix(h_, w);
  }
  uint64_t tail = 0;
  std::memcpy(&tail, data.data() + i, data.size() - i);
  h_ = Mix(h_, tail ^ (static_cast<uint64_t>(data.size() - i) << 56));
  len_ += data.size();
}

uint64_t Hasher::Digest() const {
  uint64_t z = h_ ^ len_;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::string Hasher::HexDigest() const {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(Digest()));
  return buf;
}

std::string HashHex(std::string_view data) {
  Hasher h;
  h.Update(data);
  return h.HexDigest();
}

}  // namespace jr
