// Message: any decoded OpenIGTLink message, chosen by the header's type name.
//
// decode_message() dispatches a Frame to its codec: IMAGE -> ImageVolume, TRANSFORM -> Pose,
// POLYDATA -> PolyMesh, STRING -> Text, STATUS -> Status, CAPABILITY -> CapabilityList,
// COMMAND and RTS_COMMAND -> CommandMessage, GET_STATUS / GET_CAPABIL (and other GET_ types
// with empty content) -> Query; every other type -> UnknownMessage (not an error: a peer may
// send types we ignore). Malformed content throws ProtocolError. The list of types here is
// the protocol layer's whole vocabulary; the device names and commands the daemon answers
// are documented with the daemon.
#pragma once

#include <string>
#include <variant>
#include <vector>

#include "protocol/command_codec.h"
#include "protocol/frame.h"
#include "protocol/image_volume.h"
#include "protocol/poly_mesh.h"
#include "protocol/pose.h"
#include "protocol/status_codec.h"
#include "protocol/string_codec.h"

namespace brainshift::protocol {

struct Query { std::string type; };
struct CapabilityList { std::vector<std::string> types; };
struct UnknownMessage { std::string type; };

using Message = std::variant<ImageVolume, Pose, PolyMesh, Text, Status, CapabilityList,
                             CommandMessage, Query, UnknownMessage>;

Message decode_message(const Frame& frame);

// One line describing a decoded message for listings ("IMAGE 256x256x1 x1 type 3 ...").
std::string describe(const Message& message);

// The message types decode_message understands (what we announce in CAPABILITY).
std::vector<std::string> supported_types();

}  // namespace brainshift::protocol
