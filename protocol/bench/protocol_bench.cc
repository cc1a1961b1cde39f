// brainshift_protocol_bench: encode and decode throughput of the protocol layer (in memory,
// no sockets). Prints MB/s for a 256^3 float32 IMAGE (64 MiB of voxels; encode = IMAGE
// header + CRC64 over the body, voxels borrowed; decode = FrameReader incl. CRC check +
// decode_image incl. the one voxel copy), MB/s of CRC64 alone over those voxels (ours,
// slice-by-16, and the OpenIGTLink library's bytewise crc64()) and messages/s for a stream of
// 100000 TRANSFORM messages (encode through igtl::TransformMessage, decode through the
// reader and the library). Best of 3 runs. Benchmarks report figures; they never pass or fail.
#include <algorithm>
#include <chrono>
#include <cstdio>

#include <igtl_util.h>

#include "protocol/crc64.h"
#include "protocol/frame_reader.h"
#include "protocol/image_codec.h"
#include "protocol/transform_codec.h"

namespace bp = brainshift::protocol;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

int main() {
  bp::ImageVolume v;
  v.dims_ijk = {256, 256, 256};
  v.scalar_type = bp::ScalarType::kFloat32;
  v.voxels.resize(v.voxel_bytes());
  for (std::size_t i = 0; i < v.voxels.size(); ++i) v.voxels[i] = std::byte(static_cast<unsigned char>(i * 31));
  const bp::Envelope env{bp::HeaderVersion::kV2, "Bench", 0, 1, {}};
  const double mb = static_cast<double>(v.voxel_bytes()) / 1e6;

  double best_enc = 1e30, best_dec = 1e30, best_flat = 1e30;
  std::vector<std::byte> wire;
  for (int run = 0; run < 3; ++run) {
    auto t0 = Clock::now();
    bp::WireMessage m = bp::encode_image(v, env);
    best_enc = std::min(best_enc, seconds_since(t0));
    t0 = Clock::now();
    wire = m.flatten();
    best_flat = std::min(best_flat, seconds_since(t0));
    t0 = Clock::now();
    bp::FrameReader reader;
    reader.feed(wire);
    bp::ImageVolume back = bp::decode_image(*reader.take_frame());
    best_dec = std::min(best_dec, seconds_since(t0));
    if (back.voxels != v.voxels) {
      std::fprintf(stderr, "round trip mismatch\n");
      return 1;
    }
  }
  std::printf("IMAGE 256^3 float32 (%.1f MB voxels, header v2):\n", mb);
  std::printf("  encode (header + CRC64, zero-copy voxels): %8.1f MB/s\n", mb / best_enc);
  std::printf("  flatten to one buffer (memcpy, for reference): %8.1f MB/s\n", mb / best_flat);
  std::printf("  decode (reader + CRC64 check + decode_image): %8.1f MB/s\n", mb / best_dec);

  double best_crc = 1e30, best_library_crc = 1e30;
  for (int run = 0; run < 3; ++run) {
    auto t0 = Clock::now();
    const std::uint64_t ours = bp::crc64(v.voxels);
    best_crc = std::min(best_crc, seconds_since(t0));
    t0 = Clock::now();
    const std::uint64_t library =
        ::crc64(reinterpret_cast<unsigned char*>(v.voxels.data()), v.voxels.size(), 0);
    best_library_crc = std::min(best_library_crc, seconds_since(t0));
    if (ours != library) {
      std::fprintf(stderr, "CRC64 mismatch with the library\n");
      return 1;
    }
  }
  std::printf("CRC64 over the %.1f MB of voxels:\n", mb);
  std::printf("  crc64 (slice-by-16): %8.1f MB/s\n", mb / best_crc);
  std::printf("  OpenIGTLink library crc64 (bytewise): %8.1f MB/s\n", mb / best_library_crc);

  constexpr int kTransforms = 100000;
  double best_tenc = 1e30, best_tdec = 1e30;
  for (int run = 0; run < 3; ++run) {
    std::vector<std::byte> stream;
    stream.reserve(kTransforms * 106);
    bp::Pose pose;
    auto t0 = Clock::now();
    for (int i = 0; i < kTransforms; ++i) {
      pose.X_ras_device[3] = i * 0.001;
      const bp::WireMessage m = bp::encode_transform(pose, bp::Envelope{bp::HeaderVersion::kV1, "Probe", 0, 0, {}});
      stream.insert(stream.end(), m.head.begin(), m.head.end());
    }
    best_tenc = std::min(best_tenc, seconds_since(t0));
    t0 = Clock::now();
    bp::FrameReader reader;
    std::size_t pos = 0;
    double sum = 0;
    int decoded = 0;
    while (pos < stream.size()) {
      pos += reader.feed(std::span<const std::byte>(stream).subspan(pos));
      while (auto f = reader.take_frame()) {
        sum += bp::decode_transform(*f).X_ras_device[3];
        ++decoded;
      }
    }
    best_tdec = std::min(best_tdec, seconds_since(t0));
    if (decoded != kTransforms || sum <= 0) {
      std::fprintf(stderr, "TRANSFORM stream decoded %d of %d\n", decoded, kTransforms);
      return 1;
    }
  }
  std::printf("TRANSFORM stream (%d messages, header v1, 106 bytes each):\n", kTransforms);
  std::printf("  encode: %10.0f messages/s\n", kTransforms / best_tenc);
  std::printf("  decode: %10.0f messages/s\n", kTransforms / best_tdec);
  return 0;
}
