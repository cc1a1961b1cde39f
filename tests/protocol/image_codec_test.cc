#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <numbers>

#include "expected_bytes.h"
#include "protocol/error.h"
#include "protocol/frame_reader.h"
#include "protocol/image_codec.h"

using namespace brainshift::protocol;

namespace {

Frame read_one(const WireMessage& m) {
  FrameReader r;
  const auto wire = m.flatten();
  REQUIRE(r.feed(wire) == wire.size());
  auto f = r.take_frame();
  REQUIRE(f);
  return std::move(*f);
}

// 2 x 3 x 4 volume, spacing (0.5, 1, 2) mm, axes permuted: i -> -A, j -> +R, k -> +S,
// voxel (0,0,0) at RAS (10, 20, 30).
ImageVolume sample(ScalarType type, int components) {
  ImageVolume v;
  v.dims_ijk = {2, 3, 4};
  v.components = components;
  v.scalar_type = type;
  v.X_ras_ijk = {0, 1, 0, 10,  -0.5, 0, 0, 20,  0, 0, 2, 30,  0, 0, 0, 1};
  v.voxels.resize(v.voxel_bytes());
  for (std::size_t i = 0; i < v.voxels.size(); ++i) v.voxels[i] = std::byte(static_cast<unsigned char>(i * 7 + 1));
  return v;
}

}  // namespace

TEST_CASE("IMAGE encodes to the layout of image.md with the position at the volume centre", "[image]") {
  const ImageVolume v = sample(ScalarType::kUint8, 1);
  const WireMessage m = encode_image(v, Envelope{HeaderVersion::kV1, "US", 5, 0, {}});
  // Centre = origin + X * (N - 1) / 2 with (N-1)/2 = (0.5, 1, 1.5):
  //   R = 10 + 0*0.5 + 1*1 + 0*1.5 = 11, A = 20 - 0.5*0.5 = 19.75, S = 30 + 2*1.5 = 33.
  test::Expected body;
  body.u16(1).u8(1).u8(3).u8(2).u8(1).u16(2).u16(3).u16(4);
  body.f32(0).f32(-0.5f).f32(0);  // t = i axis * spacing (RAS)
  body.f32(1).f32(0).f32(0);      // s = j axis * spacing
  body.f32(0).f32(0).f32(2);      // n = k axis * spacing
  body.f32(11).f32(19.75f).f32(33);
  body.u16(0).u16(0).u16(0).u16(2).u16(3).u16(4);
  body.append(v.voxels);
  CHECK(m.flatten() == test::message(1, "IMAGE", "US", 5, body.b));
  // The voxels are borrowed, not copied.
  CHECK(m.bulk.data() == v.voxels.data());
}

TEST_CASE("IMAGE round trips every scalar type, scalar and 3-component, v1 and v2", "[image]") {
  const auto type = GENERATE(ScalarType::kInt8, ScalarType::kUint8, ScalarType::kInt16, ScalarType::kUint16,
                             ScalarType::kInt32, ScalarType::kUint32, ScalarType::kFloat32, ScalarType::kFloat64);
  const int components = GENERATE(1, 3);
  const auto version = GENERATE(HeaderVersion::kV1, HeaderVersion::kV2);
  CAPTURE(static_cast<int>(type), components, static_cast<int>(version));
  const ImageVolume v = sample(type, components);
  const ImageVolume back = decode_image(read_one(encode_image(v, Envelope{version, "Vol", 0, 3, {}})));
  CHECK(back.dims_ijk == v.dims_ijk);
  CHECK(back.components == components);
  CHECK(back.scalar_type == type);
  CHECK(back.voxels == v.voxels);
  // Geometry goes through float32: exact here, every value is a small dyadic rational.
  CHECK(back.X_ras_ijk == v.X_ras_ijk);
}

TEST_CASE("an LPS IMAGE is converted to RAS, not misread", "[image]") {
  ImageVolume v = sample(ScalarType::kInt16, 1);
  WireMessage m = encode_image(v, Envelope{});
  // Rewrite the body as the same volume described in LPS: coord = 2, x and y of t, s, n, p negated.
  auto wire = m.flatten();
  std::byte* body = wire.data() + kHeaderSize;
  body[5] = std::byte{2};
  for (int vec = 0; vec < 4; ++vec) {
    for (int comp = 0; comp < 2; ++comp) {
      std::byte* f = body + 12 + 12 * vec + 4 * comp;
      f[0] ^= std::byte{0x80};  // flip the IEEE sign bit
    }
  }
  test::Expected fix;
  fix.u64(crc64(std::span<const std::byte>(body, wire.size() - kHeaderSize)));
  std::memcpy(wire.data() + 50, fix.b.data(), 8);
  FrameReader r;
  r.feed(wire);
  const ImageVolume back = decode_image(*r.take_frame());
  // 0 * -1 is -0.0, equal to 0.0 under ==.
  CHECK(back.X_ras_ijk == v.X_ras_ijk);
}

TEST_CASE("big-endian voxels are swapped to host order", "[image]") {
  ImageVolume v = sample(ScalarType::kUint16, 1);
  auto wire = encode_image(v, Envelope{}).flatten();
  std::byte* body = wire.data() + kHeaderSize;
  body[4] = std::byte{1};  // endian = big
  test::Expected fix;
  fix.u64(crc64(std::span<const std::byte>(body, wire.size() - kHeaderSize)));
  std::memcpy(wire.data() + 50, fix.b.data(), 8);
  FrameReader r;
  r.feed(wire);
  const ImageVolume back = decode_image(*r.take_frame());
  REQUIRE(back.voxels.size() == v.voxels.size());
  CHECK(back.voxels[0] == v.voxels[1]);
  CHECK(back.voxels[1] == v.voxels[0]);
}

TEST_CASE("IMAGE decoding refuses inconsistent content", "[image]") {
  const ImageVolume v = sample(ScalarType::kFloat32, 1);
  Frame f = read_one(encode_image(v, Envelope{HeaderVersion::kV1, "Bad", 0, 0, {}}));
  SECTION("missing voxel bytes") {
    f.body.pop_back();
    f.content_size -= 1;
    CHECK_THROWS_WITH(decode_image(f), Catch::Contains("95 voxel bytes") && Catch::Contains("need 96"));
  }
  SECTION("short header") {
    f.content_size = 71;
    CHECK_THROWS_WITH(decode_image(f), Catch::Contains("shorter than the 72-byte"));
  }
  SECTION("unknown scalar type") {
    f.body[3] = std::byte{9};
    CHECK_THROWS_WITH(decode_image(f), Catch::Contains("scalar type code 9"));
  }
  SECTION("partial subvolume") {
    f.body[67] = std::byte{1};  // subvol_size[0] = 1 instead of 2
    CHECK_THROWS_WITH(decode_image(f), Catch::Contains("partial updates"));
  }
}

TEST_CASE("IMAGE decoding refuses a singular matrix and names the column", "[image]") {
  // The encoder does not check the axes, so it writes the degenerate matrices for us.
  ImageVolume v = sample(ScalarType::kUint8, 1);
  auto& X = v.X_ras_ijk;
  const auto decode = [&] {
    return decode_image(read_one(encode_image(v, Envelope{HeaderVersion::kV1, "US_DOPPLER", 0, 0, {}})));
  };
  SECTION("all-zero axes: the first column is named") {
    for (int r = 0; r < 3; ++r) X[4 * r] = X[4 * r + 1] = X[4 * r + 2] = 0;
    CHECK_THROWS_WITH(decode(), Catch::StartsWith("IMAGE 'US_DOPPLER': matrix column 0 (i axis) has norm 0 mm (< 1e-6)"));
  }
  SECTION("one zero column") {
    X[2] = X[6] = X[10] = 0;
    CHECK_THROWS_WITH(decode(), Catch::Contains("matrix column 2 (k axis) has norm 0 mm (< 1e-6)"));
  }
  SECTION("a column of norm 1e-7 mm") {
    X[1] = 1e-7;  // j axis, was (1, 0, 0)
    CHECK_THROWS_WITH(decode(), Catch::Contains("matrix column 1 (j axis) has norm 1e-07 mm"));
  }
  SECTION("two parallel columns") {
    // k axis (0, 1.5, 0) = -3 times the i axis (0, -0.5, 0): antiparallel.
    X[2] = 0;
    X[6] = 1.5;
    X[10] = 0;
    CHECK_THROWS_WITH(decode(), Catch::Contains("linearly dependent") && Catch::Contains("|det| of the unit axes is 0") &&
                                    Catch::Contains("i-j 90, j-k 90, i-k 180 degrees"));
  }
}

TEST_CASE("IMAGE decoding accepts an oblique, anisotropic matrix", "[image]") {
  // Axes R = Rz(30 degrees) * Rx(20 degrees) (about S, about R), spacing (0.3, 0.7, 1.5) mm.
  const double a = 30 * std::numbers::pi / 180, b = 20 * std::numbers::pi / 180;
  const double R[9] = {std::cos(a), -std::sin(a) * std::cos(b), std::sin(a) * std::sin(b),
                       std::sin(a), std::cos(a) * std::cos(b), -std::cos(a) * std::sin(b),
                       0, std::sin(b), std::cos(b)};
  const double spacing[3] = {0.3, 0.7, 1.5};
  ImageVolume v = sample(ScalarType::kUint8, 1);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) v.X_ras_ijk[4 * r + c] = R[3 * r + c] * spacing[c];
  }
  const ImageVolume back = decode_image(read_one(encode_image(v, Envelope{HeaderVersion::kV1, "US_DOPPLER", 0, 0, {}})));
  // The matrix travels as float32 (relative rounding 6e-8); the origin is rebuilt from the
  // centre (about 35 mm, float32 step 4e-6 mm): 1e-5 mm covers both.
  for (int i = 0; i < 16; ++i) {
    CAPTURE(i);
    CHECK(back.X_ras_ijk[i] == Approx(v.X_ras_ijk[i]).margin(1e-5));
  }
}

TEST_CASE("IMAGE encoding refuses what the wire cannot carry", "[image]") {
  ImageVolume v = sample(ScalarType::kUint8, 1);
  v.dims_ijk[2] = 70000;
  CHECK_THROWS_WITH(encode_image(v, Envelope{}), Catch::Contains("70000"));
  v = sample(ScalarType::kUint8, 1);
  v.voxels.pop_back();
  CHECK_THROWS_WITH(encode_image(v, Envelope{}), Catch::Contains("23 bytes"));
  v = sample(ScalarType::kUint8, 1);
  CHECK_THROWS_WITH(encode_image(v, Envelope{HeaderVersion::kV1, std::string(21, 'x'), 0, 0, {}}),
                    Catch::Contains("more than 20"));
}

TEST_CASE("voxel sizes are 64-bit", "[image]") {
  ImageVolume v;
  v.dims_ijk = {2048, 2048, 2048};
  v.components = 3;
  v.scalar_type = ScalarType::kFloat64;
  CHECK(v.voxel_bytes() == 2048ull * 2048 * 2048 * 3 * 8);
}
