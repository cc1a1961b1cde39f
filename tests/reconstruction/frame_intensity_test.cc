// RGB ultrasound frames to one intensity a pixel (reconstruction/frame_intensity.h).
#include "reconstruction/frame_intensity.h"

#include <catch2/catch.hpp>

using namespace brainshift;

TEST_CASE("a grey frame sent as RGB keeps its grey values in both channels' mappings", "[reconstruction]") {
  std::vector<std::uint8_t> rgb;
  for (int v = 0; v < 256; ++v) rgb.insert(rgb.end(), {std::uint8_t(v), std::uint8_t(v), std::uint8_t(v)});
  const auto bmode = intensity_from_rgb(rgb.data(), 256, FrameChannel::kBmode);
  const auto doppler = intensity_from_rgb(rgb.data(), 256, FrameChannel::kDoppler);
  for (int v = 0; v < 256; ++v) {
    REQUIRE(bmode[v] == v);     // luminance of grey is the grey
    REQUIRE(doppler[v] == 0);   // no colour: no flow
  }
}

TEST_CASE("colour Doppler: flow towards and away from the probe both read as vessel, by saturation", "[reconstruction]") {
  const std::vector<std::uint8_t> rgb = {
      230, 20, 20,    // saturated red: flow towards the probe
      20, 40, 230,    // saturated blue: flow away
      255, 230, 0,    // yellow: fast flow towards
      140, 100, 100,  // a faint tint over grey tissue
      90, 90, 90};    // B-mode underneath
  const auto doppler = intensity_from_rgb(rgb.data(), 5, FrameChannel::kDoppler);
  CHECK(doppler == std::vector<std::uint8_t>{210, 210, 255, 40, 0});
  // The B-mode mapping of the same pixels is their BT.601 luminance.
  const auto bmode = intensity_from_rgb(rgb.data(), 5, FrameChannel::kBmode);
  CHECK(bmode[0] == 83);   // (299*230 + 587*20 + 114*20 + 500) / 1000 = 83.3
  CHECK(bmode[4] == 90);
}
