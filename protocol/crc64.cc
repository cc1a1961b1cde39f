#include "protocol/crc64.h"

#include <igtl_util.h>

namespace brainshift::protocol {

std::uint64_t crc64_update(std::uint64_t crc, std::span<const std::byte> data) {
  if (data.empty()) return crc;
  // The library's signature takes a non-const pointer; it only reads the data.
  auto* p = const_cast<unsigned char*>(reinterpret_cast<const unsigned char*>(data.data()));
  return ::crc64(p, data.size(), crc);
}

}  // namespace brainshift::protocol
