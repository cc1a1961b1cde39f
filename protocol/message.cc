#include "protocol/message.h"

#include "protocol/image_codec.h"
#include "protocol/polydata_codec.h"
#include "protocol/query_codec.h"
#include "protocol/transform_codec.h"

namespace brainshift::protocol {

Message decode_message(const Frame& frame) {
  const std::string& t = frame.header.type;
  if (t == "IMAGE") return decode_image(frame);
  if (t == "TRANSFORM") return decode_transform(frame);
  if (t == "POLYDATA") return decode_polydata(frame);
  if (t == "STRING") return decode_string(frame);
  if (t == "STATUS") return decode_status(frame);
  if (t == "CAPABILITY") return CapabilityList{decode_capability(frame)};
  if (t == "COMMAND" || t == "RTS_COMMAND") return decode_command(frame);
  if (t.starts_with("GET_")) {
    decode_query(frame, t);
    return Query{t};
  }
  return UnknownMessage{t};
}

std::string describe(const Message& message) {
  struct Visitor {
    std::string operator()(const ImageVolume& v) const {
      const auto s = v.spacing_mm();
      return "IMAGE " + std::to_string(v.dims_ijk[0]) + "x" + std::to_string(v.dims_ijk[1]) + "x" +
             std::to_string(v.dims_ijk[2]) + " components " + std::to_string(v.components) +
             " scalar type " + std::to_string(static_cast<int>(v.scalar_type)) + " spacing_mm " +
             std::to_string(s[0]) + " " + std::to_string(s[1]) + " " + std::to_string(s[2]);
    }
    std::string operator()(const Pose& p) const {
      return "TRANSFORM t_mm " + std::to_string(p.X_ras_device[3]) + " " +
             std::to_string(p.X_ras_device[7]) + " " + std::to_string(p.X_ras_device[11]);
    }
    std::string operator()(const PolyMesh& m) const {
      return "POLYDATA points " + std::to_string(m.p_ras.size()) + " lines " +
             std::to_string(m.lines.size()) + " triangles " + std::to_string(m.triangles.size());
    }
    std::string operator()(const Text& t) const { return "STRING \"" + t.text.substr(0, 60) + "\""; }
    std::string operator()(const Status& s) const {
      return "STATUS code " + std::to_string(s.code) + " " + s.error_name + " \"" + s.message.substr(0, 60) + "\"";
    }
    std::string operator()(const CapabilityList& c) const {
      std::string out = "CAPABILITY";
      for (const auto& t : c.types) out += " " + t;
      return out;
    }
    std::string operator()(const CommandMessage& c) const {
      return "COMMAND id " + std::to_string(c.command_id) + " " + c.command_name + " \"" + c.text.substr(0, 60) + "\"";
    }
    std::string operator()(const Query& q) const { return q.type; }
    std::string operator()(const UnknownMessage& u) const { return u.type + " (not decoded)"; }
  };
  return std::visit(Visitor{}, message);
}

std::vector<std::string> supported_types() {
  return {"IMAGE", "TRANSFORM", "POLYDATA", "STRING", "STATUS", "GET_STATUS",
          "GET_CAPABIL", "CAPABILITY", "COMMAND", "RTS_COMMAND"};
}

}  // namespace brainshift::protocol
