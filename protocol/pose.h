// Pose: a rigid transform as the protocol hands it to the engine (TRANSFORM on the wire).
//
// X_ras_device (row-major 4x4) maps a point in the frame of the device named in the message
// header (a tracked probe, a tool, a reference) to patient RAS millimetres:
// p_ras = X_ras_device * p_device. The last row is (0, 0, 0, 1). TRANSFORM carries the upper
// 3x4 part as float32, so about 7 significant digits survive a round trip.
#pragma once

#include "protocol/image_volume.h"

namespace brainshift::protocol {

struct Pose {
  Matrix4 X_ras_device = kIdentity4;  // rotation block unitless, translation in mm
};

}  // namespace brainshift::protocol
