// TRANSFORM <-> Pose (transform.md), body packed and unpacked by igtl::TransformMessage.
//
// Content: 12 float32, big-endian, the upper 3x4 of X_ras_device column by column:
//   R11 R21 R31  R12 R22 R32  R13 R23 R33  TX TY TZ   (translation in mm)
// i.e. 48 bytes. Any other content size is refused before the library sees it.
#pragma once

#include "protocol/frame.h"
#include "protocol/pose.h"

namespace brainshift::protocol {

inline constexpr std::size_t kTransformContentSize = 48;

WireMessage encode_transform(const Pose& pose, const Envelope& envelope);
Pose decode_transform(const Frame& frame);

}  // namespace brainshift::protocol
