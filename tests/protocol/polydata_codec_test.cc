#include <catch2/catch.hpp>

#include "expected_bytes.h"
#include "protocol/error.h"
#include "protocol/frame_reader.h"
#include "protocol/polydata_codec.h"

using namespace brainshift::protocol;

namespace {

Frame frame_with(const std::vector<std::byte>& content) {
  Frame f;
  f.header.type = "POLYDATA";
  f.header.device_name = "Mesh";
  f.body = content;
  f.content_size = content.size();
  return f;
}

PolyMesh sample() {
  PolyMesh m;
  m.p_ras = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.lines = {{0, 1, 3}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.point_scalars = {0.5f, 1, 1.5f, 2};
  m.scalars_name = "radius";
  return m;
}

}  // namespace

TEST_CASE("POLYDATA encodes to the layout of polydata.md", "[polydata]") {
  test::Expected c;
  c.u32(4).u32(0).u32(0).u32(1).u32(16).u32(2).u32(32).u32(0).u32(0).u32(1);
  c.f32(0).f32(0).f32(0).f32(1).f32(0).f32(0).f32(0).f32(1).f32(0).f32(0).f32(0).f32(1);
  c.u32(3).u32(0).u32(1).u32(3);                      // line
  c.u32(3).u32(0).u32(1).u32(2).u32(3).u32(0).u32(2).u32(3);  // polygons
  c.u8(0x00).u8(1).u32(4);                            // point scalars, 1 component, 4 values
  c.raw("radius").u8(0).u8(0);                        // "radius\0" is 7 bytes: pad to 8
  c.f32(0.5f).f32(1).f32(1.5f).f32(2);
  const auto wire = encode_polydata(sample(), Envelope{HeaderVersion::kV1, "Mesh", 0, 0, {}}).flatten();
  CHECK(wire == test::message(1, "POLYDATA", "Mesh", 0, c.b));
}

TEST_CASE("POLYDATA round trips a mesh and a vessel skeleton", "[polydata]") {
  const auto version = GENERATE(HeaderVersion::kV1, HeaderVersion::kV2);
  const PolyMesh m = sample();
  FrameReader r;
  r.feed(encode_polydata(m, Envelope{version, "Mesh", 0, 0, {}}).flatten());
  const PolyMesh back = decode_polydata(*r.take_frame());
  CHECK(back.p_ras == m.p_ras);
  CHECK(back.lines == m.lines);
  CHECK(back.triangles == m.triangles);
  CHECK(back.point_scalars == m.point_scalars);
  CHECK(back.scalars_name == "radius");
}

TEST_CASE("POLYDATA quads and strips become triangles", "[polydata]") {
  test::Expected c;
  c.u32(4).u32(0).u32(0).u32(0).u32(0).u32(1).u32(20).u32(1).u32(20).u32(0);
  for (int i = 0; i < 12; ++i) c.f32(0);
  c.u32(4).u32(0).u32(1).u32(2).u32(3);  // quad -> (0,1,2), (0,2,3)
  c.u32(4).u32(0).u32(1).u32(2).u32(3);  // strip -> (0,1,2), (2,1,3)
  const PolyMesh m = decode_polydata(frame_with(c.b));
  using T = std::array<std::uint32_t, 3>;
  CHECK(m.triangles == std::vector<T>{T{0, 1, 2}, T{0, 2, 3}, T{0, 1, 2}, T{2, 1, 3}});
}

TEST_CASE("POLYDATA decoding bounds every count and index", "[polydata]") {
  test::Expected c;
  c.u32(3).u32(0).u32(0).u32(0).u32(0);
  for (int i = 0; i < 9; ++i) c.f32(0);  // never reached when the header lies
  SECTION("cell claims more indices than its array holds") {
    c.b.resize(20);
    c.u32(1).u32(8).u32(0).u32(0).u32(0);
    for (int i = 0; i < 9; ++i) c.f32(0);
    c.u32(5).u32(0);
    CHECK_THROWS_WITH(decode_polydata(frame_with(c.b)), Catch::Contains("claims 5 points"));
  }
  SECTION("index out of range") {
    c.b.resize(20);
    c.u32(1).u32(16).u32(0).u32(0).u32(0);
    for (int i = 0; i < 9; ++i) c.f32(0);
    c.u32(3).u32(0).u32(1).u32(3);
    CHECK_THROWS_WITH(decode_polydata(frame_with(c.b)), Catch::Contains("uses point 3 of 3"));
  }
  SECTION("more points announced than present") {
    test::Expected d;
    d.u32(1000000).u32(0).u32(0).u32(0).u32(0).u32(0).u32(0).u32(0).u32(0).u32(0);
    CHECK_THROWS_WITH(decode_polydata(frame_with(d.b)), Catch::Contains("1000000 points"));
  }
  SECTION("truncated header") {
    c.b.resize(10);
    CHECK_THROWS_AS(decode_polydata(frame_with(c.b)), ProtocolError);
  }
}

TEST_CASE("POLYDATA encoding refuses bad indices and scalar counts", "[polydata]") {
  PolyMesh m = sample();
  m.triangles.push_back({0, 1, 9});
  CHECK_THROWS_WITH(encode_polydata(m, Envelope{}), Catch::Contains("uses point 9 of 4"));
  m = sample();
  m.point_scalars.pop_back();
  CHECK_THROWS_WITH(encode_polydata(m, Envelope{}), Catch::Contains("3 point scalars for 4 points"));
}
