// CRC-64 of OpenIGTLink bodies (ECMA-182 polynomial 0x42F0E1EBA9EA3693, initial value 0, no
// reflection, no final xor; check value of "123456789" is 0x6C40DF5F0B497347).
//
// Slice-by-16: sixteen 256-entry tables (32 KiB) built at compile time, 16 input bytes per step
// (bit for bit the OpenIGTLink library's bytewise crc64(), which the tests use as reference).
// It can be continued over several pieces (`crc64_update(crc64_update(0, a), b)` equals the
// CRC of a followed by b), which lets an IMAGE be checksummed without concatenating its parts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace brainshift::protocol {

std::uint64_t crc64_update(std::uint64_t crc, std::span<const std::byte> data);

inline std::uint64_t crc64(std::span<const std::byte> data) { return crc64_update(0, data); }

}  // namespace brainshift::protocol
