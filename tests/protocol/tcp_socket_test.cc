#include <catch2/catch.hpp>

#include <thread>

#include "protocol/frame_io.h"
#include "protocol/image_codec.h"
#include "protocol/string_codec.h"

using namespace brainshift::protocol;
using namespace std::chrono_literals;

TEST_CASE("an IMAGE and a STRING cross a loopback connection (port picked by the system)", "[socket]") {
  TcpListener listener;
  REQUIRE(listener.port() != 0);
  ImageVolume v;
  v.dims_ijk = {64, 64, 32};
  v.scalar_type = ScalarType::kFloat32;
  v.voxels.resize(v.voxel_bytes());
  for (std::size_t i = 0; i < v.voxels.size(); ++i) v.voxels[i] = std::byte(static_cast<unsigned char>(i));
  std::thread sender([&] {
    TcpStream s = TcpStream::connect("127.0.0.1", listener.port(), 2000ms);
    send_message(s, encode_image(v, Envelope{HeaderVersion::kV2, "US", 0, 1, {}}), 2000ms);
    send_message(s, encode_string(Text{3, "done"}, Envelope{}), 2000ms);
  });
  TcpStream peer = listener.accept(2000ms);
  FrameReader reader;
  auto image = receive_frame(peer, reader, ReadTimeouts{2000ms, 5000ms});
  auto text = receive_frame(peer, reader, ReadTimeouts{2000ms, 5000ms});
  auto end = receive_frame(peer, reader, ReadTimeouts{2000ms, 5000ms});
  sender.join();
  REQUIRE(image);
  CHECK(decode_image(*image).voxels == v.voxels);
  REQUIRE(text);
  CHECK(decode_string(*text).text == "done");
  CHECK_FALSE(end);  // clean close between messages
}

TEST_CASE("a stalled sender costs a timeout, not a thread forever", "[socket]") {
  TcpListener listener;
  TcpStream client = TcpStream::connect("127.0.0.1", listener.port(), 2000ms);
  TcpStream peer = listener.accept(2000ms);
  const auto wire = encode_string(Text{3, "never finished"}, Envelope{}).flatten();
  client.write_all({std::span(wire).first(30)}, 1000ms);  // half a header, then silence
  FrameReader reader;
  CHECK_THROWS_AS(receive_frame(peer, reader, ReadTimeouts{100ms, 1000ms}), TimeoutError);
}

TEST_CASE("a peer closing inside a message is an error", "[socket]") {
  TcpListener listener;
  TcpStream client = TcpStream::connect("127.0.0.1", listener.port(), 2000ms);
  TcpStream peer = listener.accept(2000ms);
  const auto wire = encode_string(Text{3, "cut"}, Envelope{}).flatten();
  client.write_all({std::span(wire).first(wire.size() - 1)}, 1000ms);
  client.close();
  FrameReader reader;
  CHECK_THROWS_WITH(receive_frame(peer, reader, ReadTimeouts{1000ms, 2000ms}), Catch::Contains("1 bytes missing"));
}

TEST_CASE("connecting to a closed port fails with the address", "[socket]") {
  std::uint16_t port = 0;
  {
    TcpListener l;
    port = l.port();
  }
  CHECK_THROWS_WITH(TcpStream::connect("127.0.0.1", port, 500ms), Catch::Contains("127.0.0.1:" + std::to_string(port)));
}
