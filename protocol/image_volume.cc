#include "protocol/image_volume.h"

#include <cmath>
#include <string>

#include "protocol/error.h"

namespace brainshift::protocol {

bool is_scalar_type_code(std::uint8_t code) {
  switch (code) {
    case 2: case 3: case 4: case 5: case 6: case 7: case 10: case 11: return true;
    default: return false;
  }
}

std::size_t scalar_size(ScalarType type) {
  switch (type) {
    case ScalarType::kInt8: case ScalarType::kUint8: return 1;
    case ScalarType::kInt16: case ScalarType::kUint16: return 2;
    case ScalarType::kInt32: case ScalarType::kUint32: case ScalarType::kFloat32: return 4;
    case ScalarType::kFloat64: return 8;
  }
  throw ProtocolError("scalar type code " + std::to_string(static_cast<int>(type)) + " is unknown");
}

std::uint64_t ImageVolume::voxel_count() const {
  std::uint64_t n = 1;
  for (auto d : dims_ijk) n *= static_cast<std::uint64_t>(d < 0 ? 0 : d);
  return n;
}

std::uint64_t ImageVolume::voxel_bytes() const {
  return voxel_count() * static_cast<std::uint64_t>(components < 0 ? 0 : components) *
         scalar_size(scalar_type);
}

std::array<double, 3> ImageVolume::spacing_mm() const {
  std::array<double, 3> s{};
  for (int c = 0; c < 3; ++c) {
    s[c] = std::sqrt(X_ras_ijk[c] * X_ras_ijk[c] + X_ras_ijk[4 + c] * X_ras_ijk[4 + c] +
                     X_ras_ijk[8 + c] * X_ras_ijk[8 + c]);
  }
  return s;
}

}  // namespace brainshift::protocol
