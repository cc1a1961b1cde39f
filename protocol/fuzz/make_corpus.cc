// brainshift_protocol_make_corpus DIR: writes the fuzzer's seed corpus (fuzz_protocol.cc modes)
// from our own encoders: one valid message of every supported type in header v1 and v2 as a
// stream (modes 0 and 1), each content alone (mode 2), and a small recording (mode 3).
// Deterministic: the same files every run. The committed corpus in protocol/fuzz/corpus was
// made with it.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "protocol/command_codec.h"
#include "protocol/image_codec.h"
#include "protocol/message.h"
#include "protocol/polydata_codec.h"
#include "protocol/query_codec.h"
#include "protocol/recording_reader.h"
#include "protocol/recording_writer.h"
#include "protocol/transform_codec.h"

namespace bp = brainshift::protocol;

namespace {

void write_file(const std::filesystem::path& path, std::uint8_t mode, std::uint8_t arg,
                const std::vector<std::byte>& payload) {
  std::ofstream out(path, std::ios::binary);
  out.put(static_cast<char>(mode));
  if (mode != 3) out.put(static_cast<char>(arg));
  out.write(reinterpret_cast<const char*>(payload.data()), static_cast<std::streamsize>(payload.size()));
}

std::vector<bp::WireMessage> samples(bp::HeaderVersion version, bp::ImageVolume& image) {
  bp::Envelope env{version, "Seed", 0x0000000100000000ull, 7, {}};
  if (version == bp::HeaderVersion::kV2) env.metadata = {{"Unit", 3, "mm"}};
  image.dims_ijk = {2, 2, 2};
  image.components = 1;
  image.scalar_type = bp::ScalarType::kInt16;
  image.voxels.assign(image.voxel_bytes(), std::byte{1});
  bp::PolyMesh mesh;
  mesh.p_ras = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.triangles = {{0, 1, 2}};
  mesh.lines = {{0, 1}};
  mesh.point_scalars = {1, 2, 3};
  mesh.scalars_name = "radius_mm";
  std::vector<bp::WireMessage> out;
  out.push_back(bp::encode_image(image, env));
  out.push_back(bp::encode_transform(bp::Pose{}, env));
  out.push_back(bp::encode_polydata(mesh, env));
  out.push_back(bp::encode_string(bp::Text{3, "<Command Name=\"Ping\"/>"}, env));
  out.push_back(bp::encode_status(bp::status_for(bp::ErrorKind::kBusy, "registration running"), env));
  out.push_back(bp::encode_query("GET_STATUS", env));
  out.push_back(bp::encode_query("GET_CAPABIL", env));
  out.push_back(bp::encode_capability(bp::supported_types(), env));
  out.push_back(bp::encode_command("COMMAND", bp::CommandMessage{1, "Ping", 3, "<Command Name=\"Ping\" />"}, env));
  out.push_back(bp::encode_command("RTS_COMMAND", bp::CommandMessage{1, "Ping", 3, "<CommandReply Name=\"Ping\" Status=\"SUCCESS\" />"}, env));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: brainshift_protocol_make_corpus DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  const auto types = bp::supported_types();
  for (auto version : {bp::HeaderVersion::kV1, bp::HeaderVersion::kV2}) {
    bp::ImageVolume image;
    const int v = static_cast<int>(version);
    for (const auto& m : samples(version, image)) {
      const auto wire = m.flatten();
      bp::FrameReader reader;
      reader.feed(wire);
      const bp::Frame f = *reader.take_frame();
      const std::string base = f.header.type + "_v" + std::to_string(v);
      write_file(dir / ("stream_" + base), 0, 255, wire);
      write_file(dir / ("nocrc_" + base), 1, 7, wire);
      if (version == bp::HeaderVersion::kV1) {
        std::uint8_t selector = 0;
        for (std::size_t i = 0; i < types.size(); ++i) {
          if (types[i] == f.header.type) selector = static_cast<std::uint8_t>(i);
        }
        const auto c = f.content();
        write_file(dir / ("content_" + f.header.type), 2, selector, std::vector<std::byte>(c.begin(), c.end()));
      }
    }
  }
  const auto rec_path = dir / "recording.tmp";
  std::filesystem::remove(rec_path);
  {
    bp::RecordingWriter writer(rec_path);
    bp::ImageVolume image;
    std::int64_t t = 1000;
    for (const auto& m : samples(bp::HeaderVersion::kV1, image)) writer.append(bp::Direction::kReceived, t++, m);
  }
  std::ifstream in(rec_path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string s = ss.str();
  std::vector<std::byte> rec(reinterpret_cast<const std::byte*>(s.data()), reinterpret_cast<const std::byte*>(s.data()) + s.size());
  write_file(dir / "recording", 3, 0, rec);
  std::filesystem::remove(rec_path);
  return 0;
}
