// ImageVolume: a plain 3-D image as the protocol hands it to the engine (no ITK, no Eigen).
//
// Voxel (i, j, k), component c lives at byte offset
//   ((k * dims_ijk[1] + j) * dims_ijk[0] + i) * components * bytes + c * bytes
// (i fastest, components interleaved, host byte order), bytes = scalar_size(scalar_type).
// X_ras_ijk (row-major 4x4) maps a voxel index (i, j, k, 1) to patient RAS millimetres: its
// first three columns are the i, j, k axis directions scaled by the spacing in mm, its last
// column the RAS position of voxel (0, 0, 0)'s centre. Sizes are 64-bit everywhere: a
// 1024^3 float volume is 4 GiB and must not overflow.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace brainshift::protocol {

// The scalar types of OpenIGTLink IMAGE (image.md), with their wire codes.
enum class ScalarType : std::uint8_t {
  kInt8 = 2, kUint8 = 3, kInt16 = 4, kUint16 = 5, kInt32 = 6, kUint32 = 7,
  kFloat32 = 10, kFloat64 = 11,
};

// Bytes per scalar; throws ProtocolError for a code that is not a ScalarType.
std::size_t scalar_size(ScalarType type);
bool is_scalar_type_code(std::uint8_t code);

using Matrix4 = std::array<double, 16>;  // row-major 4x4

inline constexpr Matrix4 kIdentity4 = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

struct ImageVolume {
  std::array<std::int64_t, 3> dims_ijk{0, 0, 0};  // voxels along i, j, k
  int components = 1;                             // 1 (scalar) or 3 (vector)
  ScalarType scalar_type = ScalarType::kFloat32;
  Matrix4 X_ras_ijk = kIdentity4;                 // index -> RAS mm (see above)
  std::vector<std::byte> voxels;                  // voxel_bytes() bytes, host order

  std::uint64_t voxel_count() const;  // dims product, 64-bit
  std::uint64_t voxel_bytes() const;  // voxel_count * components * scalar_size
  std::array<double, 3> spacing_mm() const;  // column norms of X_ras_ijk
};

}  // namespace brainshift::protocol
