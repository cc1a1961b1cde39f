#include "protocol/transform_codec.h"

#include <cmath>

#include <igtlTransformMessage.h>

#include "protocol/error.h"
#include "protocol/library_body.h"

namespace brainshift::protocol {

WireMessage encode_transform(const Pose& pose, const Envelope& envelope) {
  igtl::TransformMessage::Pointer msg = igtl::TransformMessage::New();
  igtl::Matrix4x4 m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[r][c] = static_cast<float>(pose.X_ras_device[4 * r + c]);
  msg->SetMatrix(m);
  const auto content = packed_content(*msg);
  return encode_message("TRANSFORM", envelope, content);
}

Pose decode_transform(const Frame& frame) {
  if (frame.content_size != kTransformContentSize) {
    throw ProtocolError("TRANSFORM '" + frame.header.device_name + "': content of " +
                        std::to_string(frame.content_size) + " bytes, expected 48");
  }
  igtl::TransformMessage::Pointer msg = igtl::TransformMessage::New();
  unpack_with_library(*msg, frame);
  igtl::Matrix4x4 m;
  msg->GetMatrix(m);
  Pose pose;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      if (!std::isfinite(m[r][c])) {
        throw ProtocolError("TRANSFORM '" + frame.header.device_name + "': element (" +
                            std::to_string(r) + ", " + std::to_string(c) + ") is not finite");
      }
      pose.X_ras_device[4 * r + c] = m[r][c];
    }
  }
  return pose;
}

}  // namespace brainshift::protocol
