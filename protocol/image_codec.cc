#include "protocol/image_codec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

#include <igtl_image.h>

#include "protocol/error.h"

namespace brainshift::protocol {
namespace {

constexpr std::uint8_t kHostEndian =
    std::endian::native == std::endian::little ? IGTL_IMAGE_ENDIAN_LITTLE : IGTL_IMAGE_ENDIAN_BIG;

std::string name_of(const Envelope& e) { return "IMAGE '" + e.device_name + "'"; }

void swap_scalars(std::vector<std::byte>& data, std::size_t width) {
  if (width == 1) return;
  for (std::size_t i = 0; i + width <= data.size(); i += width) {
    std::reverse(data.begin() + static_cast<std::ptrdiff_t>(i),
                 data.begin() + static_cast<std::ptrdiff_t>(i + width));
  }
}

std::string number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", x);
  return text;
}

}  // namespace

void check_image_axes(const ImageVolume& v, const std::string& what) {
  constexpr double kMinSpacingMm = 1e-6, kMinUnitDet = 1e-6;
  constexpr const char* kAxis[3] = {"i", "j", "k"};
  const std::array<double, 3> spacing = v.spacing_mm();
  std::array<std::array<double, 3>, 3> u{};  // u[c] = unit direction of the axis of column c
  for (int c = 0; c < 3; ++c) {
    if (spacing[c] < kMinSpacingMm) {
      throw ProtocolError(what + ": matrix column " + std::to_string(c) + " (" + kAxis[c] +
                          " axis) has norm " + number(spacing[c]) +
                          " mm (< 1e-6): singular orientation/spacing");
    }
    for (int r = 0; r < 3; ++r) u[c][r] = v.X_ras_ijk[4 * r + c] / spacing[c];
  }
  const auto cross = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return std::array<double, 3>{a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  };
  const auto dot = [](const std::array<double, 3>& a, const std::array<double, 3>& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  };
  const double det = dot(cross(u[0], u[1]), u[2]);
  if (std::abs(det) < kMinUnitDet) {
    // The angles between the axes tell which of them are (anti)parallel.
    const auto degrees = [&](int a, int b) {
      const auto n = cross(u[a], u[b]);
      return number(std::atan2(std::sqrt(dot(n, n)), dot(u[a], u[b])) * 180 / std::numbers::pi);
    };
    throw ProtocolError(what + ": matrix columns 0, 1, 2 (i, j, k axes) are linearly dependent: " +
                        "|det| of the unit axes is " + number(std::abs(det)) + " (< 1e-6), angles i-j " +
                        degrees(0, 1) + ", j-k " + degrees(1, 2) + ", i-k " + degrees(0, 2) +
                        " degrees: singular orientation");
  }
}

WireMessage encode_image(const ImageVolume& v, const Envelope& envelope) {
  const std::string what = name_of(envelope);
  for (int a = 0; a < 3; ++a) {
    if (v.dims_ijk[a] < 1 || v.dims_ijk[a] > 65535) {
      throw ProtocolError(what + ": size " + std::to_string(v.dims_ijk[a]) + " along axis " +
                          std::to_string(a) + " is outside 1..65535");
    }
  }
  if (v.components < 1 || v.components > 255) {
    throw ProtocolError(what + ": " + std::to_string(v.components) + " components, not 1..255");
  }
  if (v.voxels.size() != v.voxel_bytes()) {
    throw ProtocolError(what + ": voxel buffer has " + std::to_string(v.voxels.size()) +
                        " bytes, the geometry needs " + std::to_string(v.voxel_bytes()));
  }
  const auto& X = v.X_ras_ijk;
  if (X[12] != 0 || X[13] != 0 || X[14] != 0 || X[15] != 1) {
    throw ProtocolError(what + ": X_ras_ijk last row is (" + std::to_string(X[12]) + ", " +
                        std::to_string(X[13]) + ", " + std::to_string(X[14]) + ", " +
                        std::to_string(X[15]) + "), not (0, 0, 0, 1)");
  }
  igtl_image_header h{};
  h.version = IGTL_IMAGE_HEADER_VERSION;
  h.num_components = static_cast<igtl_uint8>(v.components);
  h.scalar_type = static_cast<igtl_uint8>(v.scalar_type);
  h.endian = kHostEndian;
  h.coord = IGTL_IMAGE_COORD_RAS;
  for (int r = 0; r < 3; ++r) {
    // Centre of the volume: X * ((N - 1) / 2) in homogeneous index coordinates.
    double centre = X[4 * r + 3];
    for (int c = 0; c < 3; ++c) {
      centre += X[4 * r + c] * (static_cast<double>(v.dims_ijk[c]) - 1.0) / 2.0;
      h.matrix[3 * c + r] = static_cast<igtl_float32>(X[4 * r + c]);
    }
    h.matrix[9 + r] = static_cast<igtl_float32>(centre);
    h.size[r] = static_cast<igtl_uint16>(v.dims_ijk[r]);
    h.subvol_size[r] = h.size[r];
    h.subvol_offset[r] = 0;
  }
  igtl_image_convert_byte_order(&h);
  std::vector<std::byte> head(kImageHeaderSize);
  std::memcpy(head.data(), &h, kImageHeaderSize);
  return encode_message("IMAGE", envelope, head, v.voxels);
}

ImageVolume decode_image(const Frame& frame) {
  const std::string what = "IMAGE '" + frame.header.device_name + "'";
  const auto content = frame.content();
  if (content.size() < kImageHeaderSize) {
    throw ProtocolError(what + ": content of " + std::to_string(content.size()) +
                        " bytes is shorter than the 72-byte image header");
  }
  igtl_image_header h;
  std::memcpy(&h, content.data(), kImageHeaderSize);
  igtl_image_convert_byte_order(&h);
  if (h.version != IGTL_IMAGE_HEADER_VERSION) {
    throw ProtocolError(what + ": image header version " + std::to_string(h.version) + " is not 1");
  }
  if (h.num_components < 1) throw ProtocolError(what + ": 0 components per voxel");
  if (!is_scalar_type_code(h.scalar_type)) {
    throw ProtocolError(what + ": scalar type code " + std::to_string(h.scalar_type) + " is unknown");
  }
  if (h.endian != IGTL_IMAGE_ENDIAN_BIG && h.endian != IGTL_IMAGE_ENDIAN_LITTLE) {
    throw ProtocolError(what + ": endian code " + std::to_string(h.endian) + " is not 1 or 2");
  }
  if (h.coord != IGTL_IMAGE_COORD_RAS && h.coord != IGTL_IMAGE_COORD_LPS) {
    throw ProtocolError(what + ": coordinate code " + std::to_string(h.coord) + " is not 1 (RAS) or 2 (LPS)");
  }
  ImageVolume v;
  v.components = h.num_components;
  v.scalar_type = static_cast<ScalarType>(h.scalar_type);
  for (int a = 0; a < 3; ++a) {
    if (h.size[a] == 0) throw ProtocolError(what + ": size 0 along axis " + std::to_string(a));
    if (h.subvol_offset[a] != 0 || h.subvol_size[a] != h.size[a]) {
      throw ProtocolError(what + ": subvolume offset " + std::to_string(h.subvol_offset[a]) +
                          " size " + std::to_string(h.subvol_size[a]) + " along axis " +
                          std::to_string(a) + " is not the whole volume of " +
                          std::to_string(h.size[a]) + " (partial updates are not supported)");
    }
    v.dims_ijk[a] = h.size[a];
  }
  const std::uint64_t expected = v.voxel_bytes();
  const std::uint64_t got = content.size() - kImageHeaderSize;
  if (got != expected) {
    throw ProtocolError(what + ": " + std::to_string(got) + " voxel bytes, but " +
                        std::to_string(v.dims_ijk[0]) + "x" + std::to_string(v.dims_ijk[1]) + "x" +
                        std::to_string(v.dims_ijk[2]) + "x" + std::to_string(v.components) +
                        " scalars need " + std::to_string(expected));
  }
  // LPS -> RAS: negate the x and y components of the axes and of the centre.
  const double flip[3] = {h.coord == IGTL_IMAGE_COORD_LPS ? -1.0 : 1.0,
                          h.coord == IGTL_IMAGE_COORD_LPS ? -1.0 : 1.0, 1.0};
  auto& X = v.X_ras_ijk;
  for (int r = 0; r < 3; ++r) {
    double origin = flip[r] * static_cast<double>(h.matrix[9 + r]);
    for (int c = 0; c < 3; ++c) {
      X[4 * r + c] = flip[r] * static_cast<double>(h.matrix[3 * c + r]);
      origin -= X[4 * r + c] * (static_cast<double>(v.dims_ijk[c]) - 1.0) / 2.0;
    }
    X[4 * r + 3] = origin;
  }
  for (double x : X) {
    if (!std::isfinite(x)) throw ProtocolError(what + ": matrix has a non-finite value");
  }
  check_image_axes(v, what);
  const auto voxels = content.subspan(kImageHeaderSize);
  v.voxels.assign(voxels.begin(), voxels.end());
  if (h.endian != kHostEndian) swap_scalars(v.voxels, scalar_size(v.scalar_type));
  return v;
}

}  // namespace brainshift::protocol
