// In-process interop with the OpenIGTLink 1.11 classes: what we encode, the library decodes
// with its CRC check on; what the library packs, we decode.
#include <catch2/catch.hpp>

#include <cstring>

#include <igtlCapabilityMessage.h>
#include <igtlImageMessage.h>
#include <igtlMessageHeader.h>
#include <igtlPolyDataMessage.h>
#include <igtlStatusMessage.h>
#include <igtlStringMessage.h>
#include <igtlTransformMessage.h>

#include "protocol/frame_reader.h"
#include "protocol/image_codec.h"
#include "protocol/polydata_codec.h"
#include "protocol/query_codec.h"
#include "protocol/status_codec.h"
#include "protocol/string_codec.h"
#include "protocol/transform_codec.h"

using namespace brainshift::protocol;

namespace {

// Feeds our v1 bytes to a library class the way the example receivers do; returns Unpack(1).
template <typename Msg>
typename Msg::Pointer library_receive(const std::vector<std::byte>& wire) {
  igtl::MessageHeader::Pointer h = igtl::MessageHeader::New();
  h->InitPack();
  std::memcpy(h->GetPackPointer(), wire.data(), kHeaderSize);
  h->Unpack();
  typename Msg::Pointer m = Msg::New();
  m->SetMessageHeader(h);
  m->AllocatePack();
  REQUIRE(static_cast<std::size_t>(m->GetPackBodySize()) == wire.size() - kHeaderSize);
  std::memcpy(m->GetPackBodyPointer(), wire.data() + kHeaderSize, wire.size() - kHeaderSize);
  const int r = m->Unpack(1);
  REQUIRE((r & igtl::MessageHeader::UNPACK_BODY) != 0);  // CRC checked by the library
  return m;
}

Frame our_receive(igtl::MessageBase& m) {
  m.Pack();
  const auto* p = static_cast<const std::byte*>(m.GetPackPointer());
  FrameReader r;
  const std::vector<std::byte> wire(p, p + m.GetPackSize());
  REQUIRE(r.feed(wire) == wire.size());
  auto f = r.take_frame();
  REQUIRE(f);
  return std::move(*f);
}

}  // namespace

TEST_CASE("library reads our IMAGE with RAS geometry and centre position", "[compat]") {
  ImageVolume v;
  v.dims_ijk = {4, 3, 2};
  v.scalar_type = ScalarType::kInt16;
  v.X_ras_ijk = {1, 0, 0, -10, 0, 1, 0, 0, 0, 0, 2.5, 5, 0, 0, 0, 1};
  v.voxels.resize(v.voxel_bytes(), std::byte{3});
  auto m = library_receive<igtl::ImageMessage>(encode_image(v, Envelope{HeaderVersion::kV1, "Vol", 0, 0, {}}).flatten());
  int size[3];
  float spacing[3], origin[3];
  m->GetDimensions(size);
  m->GetSpacing(spacing);
  m->GetOrigin(origin);
  CHECK(size[0] == 4);
  CHECK(size[2] == 2);
  CHECK(spacing[2] == 2.5f);
  CHECK(m->GetScalarType() == igtl::ImageMessage::TYPE_INT16);
  CHECK(m->GetCoordinateSystem() == igtl::ImageMessage::COORDINATE_RAS);
  // Centre: (-10 + 1.5, 0 + 1, 5 + 2.5 * 0.5).
  CHECK(origin[0] == -8.5f);
  CHECK(origin[1] == 1.0f);
  CHECK(origin[2] == 6.25f);
}

TEST_CASE("we read the library's IMAGE, in RAS and in LPS", "[compat]") {
  const bool lps = GENERATE(false, true);
  igtl::ImageMessage::Pointer m = igtl::ImageMessage::New();
  int size[3] = {3, 2, 1};
  float spacing[3] = {1, 2, 3};
  m->SetDimensions(size);
  m->SetSpacing(spacing);
  m->SetScalarType(igtl::ImageMessage::TYPE_FLOAT32);
  m->SetDeviceName("Lib");
  m->SetOrigin(1, 2, 3);  // the centre
  if (lps) m->SetCoordinateSystem(igtl::ImageMessage::COORDINATE_LPS);
  m->AllocateScalars();
  std::memset(m->GetScalarPointer(), 0, m->GetImageSize());
  const ImageVolume v = decode_image(our_receive(*m));
  CHECK(v.dims_ijk == std::array<std::int64_t, 3>{3, 2, 1});
  const double sign = lps ? -1 : 1;
  // Identity directions: voxel 0 = centre - S * (N - 1) / 2, then x, y negated for LPS.
  CHECK(v.X_ras_ijk[0] == sign * 1);
  CHECK(v.X_ras_ijk[5] == sign * 2);
  CHECK(v.X_ras_ijk[10] == 3);
  CHECK(v.X_ras_ijk[3] == sign * 1 - sign * 1 * 1.0);
  CHECK(v.X_ras_ijk[7] == sign * 2 - sign * 2 * 0.5);
  CHECK(v.X_ras_ijk[11] == 3);
}

TEST_CASE("TRANSFORM, STRING, STATUS, CAPABILITY interoperate both ways", "[compat]") {
  Pose pose;
  pose.X_ras_device = {0, -1, 0, 1, 1, 0, 0, 2, 0, 0, 1, 3, 0, 0, 0, 1};
  auto t = library_receive<igtl::TransformMessage>(encode_transform(pose, Envelope{}).flatten());
  igtl::Matrix4x4 mat;
  t->GetMatrix(mat);
  CHECK(mat[0][1] == -1.0f);
  CHECK(mat[1][0] == 1.0f);
  CHECK(mat[2][3] == 3.0f);
  CHECK(decode_transform(our_receive(*t)).X_ras_device == pose.X_ras_device);

  auto s = library_receive<igtl::StringMessage>(encode_string(Text{3, "ping"}, Envelope{}).flatten());
  CHECK(std::string(s->GetString()) == "ping");
  CHECK(decode_string(our_receive(*s)).text == "ping");

  auto st = library_receive<igtl::StatusMessage>(
      encode_status(status_for(ErrorKind::kNotReady, "no model"), Envelope{}).flatten());
  CHECK(st->GetCode() == igtl::StatusMessage::STATUS_NOT_READY);
  CHECK(std::string(st->GetStatusString()) == "no model");
  CHECK(std::string(st->GetErrorName()) == "NotReady");
  CHECK(decode_status(our_receive(*st)).message == "no model");

  auto cap = library_receive<igtl::CapabilityMessage>(
      encode_capability({"IMAGE", "GET_CAPABIL"}, Envelope{}).flatten());
  REQUIRE(cap->GetNumberOfTypes() == 2);
  CHECK(std::string(cap->GetType(1)) == "GET_CAPABIL");
  CHECK(decode_capability(our_receive(*cap)) == std::vector<std::string>{"IMAGE", "GET_CAPABIL"});
}

TEST_CASE("POLYDATA interoperates with igtl::PolyDataMessage both ways", "[compat]") {
  PolyMesh mesh;
  mesh.p_ras = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  mesh.lines = {{0, 1, 2}};
  mesh.triangles = {{0, 1, 2}};
  mesh.point_scalars = {1, 2, 3};
  mesh.scalars_name = "radius";
  auto m = library_receive<igtl::PolyDataMessage>(encode_polydata(mesh, Envelope{}).flatten());
  REQUIRE(m->GetPoints()->GetNumberOfPoints() == 3);
  igtlFloat32 p[3];
  m->GetPoints()->GetPoint(1, p);
  CHECK(p[0] == 1.0f);
  REQUIRE(m->GetPolygons()->GetNumberOfCells() == 1);
  REQUIRE(m->GetLines()->GetNumberOfCells() == 1);
  REQUIRE(m->GetNumberOfAttributes() == 1);
  igtl::PolyDataAttribute* a = m->GetAttribute(0);
  CHECK(std::string(a->GetName()) == "radius");
  CHECK(a->GetType() == igtl::PolyDataAttribute::POINT_SCALAR);
  igtlFloat32 values[3];
  a->GetData(values);
  CHECK(values[2] == 3.0f);

  const PolyMesh back = decode_polydata(our_receive(*m));
  CHECK(back.p_ras == mesh.p_ras);
  CHECK(back.triangles == mesh.triangles);
  CHECK(back.lines == mesh.lines);
  CHECK(back.point_scalars == mesh.point_scalars);
}
