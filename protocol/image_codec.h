// IMAGE <-> ImageVolume (image.md; body layout through the library's igtl_image_header).
//
// Content: 72-byte image header (uint16 version = 1, uint8 components, uint8 scalar type,
// uint8 endian 1 big / 2 little, uint8 coord 1 RAS / 2 LPS, uint16 size[3], float32 matrix
// (tx ty tz sx sy sz nx ny nz px py pz), uint16 subvolume offset[3] and size[3]) then voxels.
// (t, s, n) are the i, j, k axes times the spacing in mm; p is the volume CENTRE:
//   p = origin + R * S * (N - 1) / 2   (R direction matrix, S spacing, N size)
// We send RAS, host (little-endian) voxel order, the whole volume as one subvolume, voxels
// borrowed from the ImageVolume without copying. An incoming LPS image is converted to RAS
// (x and y of t, s, n, p negated); big-endian voxels are swapped; partial subvolumes are refused.
// Decoding also refuses a matrix that cannot map voxels to RAS: a non-finite value, an axis
// (column t, s or n) whose norm, the spacing, is below 1e-6 mm, or unit axes that span no
// volume, |det(t/|t|, s/|s|, n/|n|)| < 1e-6 (1 for orthogonal axes, 0 for parallel ones; it
// is at most the sine of the angle between any two axes, so axes within 1e-6 rad of each
// other are refused, while float32 rounding moves an orthonormal det by about 1e-7).
#pragma once

#include "protocol/frame.h"
#include "protocol/image_volume.h"

namespace brainshift::protocol {

inline constexpr std::size_t kImageHeaderSize = 72;

// The WireMessage borrows volume.voxels: keep the volume alive until the message is sent.
WireMessage encode_image(const ImageVolume& volume, const Envelope& envelope);

ImageVolume decode_image(const Frame& frame);

// The axis check of decode_image, for a matrix composed after decoding (an IMAGE posed by a
// TRANSFORM): throws ProtocolError naming `what`, the column and the value. X_ras_ijk must
// be finite.
void check_image_axes(const ImageVolume& volume, const std::string& what);

}  // namespace brainshift::protocol
