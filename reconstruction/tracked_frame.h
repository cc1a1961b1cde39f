// One tracked 2D ultrasound frame, as PLUS streams and records them (issue 16): an 8-bit
// image and where its pixels are in the tracker's Reference frame.
//
// Pixel (column c, row r) of the image is at
//     p_ref = image_to_reference_mm * (c, r, 0, 1)^T
// in mm, with image_to_reference_mm = ProbeToReference * ImageToProbe (PLUS's names; the
// ImageToProbe calibration holds the pixel spacing, so its columns are in mm per pixel).
// Matrices are 4x4 row-major, like Volume::X_ras_ijk (core/volume.h).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace brainshift {

using Matrix4Rows = std::array<double, 16>;  // 4x4, row-major

inline constexpr Matrix4Rows kIdentity4{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};

struct TrackedFrame {
  int columns = 0;                   // image width, pixels
  int rows = 0;                      // image height, pixels
  std::vector<std::uint8_t> pixels;  // columns * rows, row after row (pixel (c, r) at r * columns + c)
  Matrix4Rows image_to_reference_mm = kIdentity4;
  double timestamp_s = 0;            // tracker clock, s
  bool pose_valid = true;            // false: the tracker lost the probe for this frame
};

}  // namespace brainshift
