#include <catch2/catch.hpp>

#include "expected_bytes.h"
#include "protocol/frame_reader.h"
#include "protocol/transform_codec.h"

using namespace brainshift::protocol;

TEST_CASE("TRANSFORM encodes column by column as in transform.md", "[transform]") {
  // 90 degrees about S: x_ras = -y_probe, y_ras = x_probe; translation (1, 2, 3) mm.
  Pose pose;
  pose.X_ras_device = {0, -1, 0, 1,  1, 0, 0, 2,  0, 0, 1, 3,  0, 0, 0, 1};
  test::Expected body;
  body.f32(0).f32(1).f32(0);   // R11 R21 R31
  body.f32(-1).f32(0).f32(0);  // R12 R22 R32
  body.f32(0).f32(0).f32(1);   // R13 R23 R33
  body.f32(1).f32(2).f32(3);   // TX TY TZ
  const auto wire = encode_transform(pose, Envelope{HeaderVersion::kV1, "Probe", 0, 0, {}}).flatten();
  CHECK(wire == test::message(1, "TRANSFORM", "Probe", 0, body.b));

  FrameReader r;
  r.feed(wire);
  CHECK(decode_transform(*r.take_frame()).X_ras_device == pose.X_ras_device);
}

TEST_CASE("TRANSFORM round trips through header v2", "[transform]") {
  Pose pose;
  pose.X_ras_device[3] = -12.5;
  const auto wire = encode_transform(pose, Envelope{HeaderVersion::kV2, "Probe", 0, 77, {{"Status", 3, "OK"}}}).flatten();
  FrameReader r;
  r.feed(wire);
  auto f = r.take_frame();
  REQUIRE(f);
  CHECK(f->content_size == 48);
  CHECK(f->message_id == 77);
  CHECK(decode_transform(*f).X_ras_device == pose.X_ras_device);
}

TEST_CASE("TRANSFORM content of another size is refused", "[transform]") {
  Frame f;
  f.header.type = "TRANSFORM";
  f.header.device_name = "P";
  f.body.resize(47);
  f.content_size = 47;
  CHECK_THROWS_WITH(decode_transform(f), Catch::Contains("47 bytes, expected 48"));
}
