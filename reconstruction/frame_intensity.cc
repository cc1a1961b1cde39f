#include "reconstruction/frame_intensity.h"

#include <algorithm>

namespace brainshift {

std::vector<std::uint8_t> intensity_from_rgb(const std::uint8_t* rgb, std::size_t pixels, FrameChannel channel) {
  std::vector<std::uint8_t> out(pixels);
  for (std::size_t p = 0; p < pixels; ++p) {
    const unsigned r = rgb[3 * p], g = rgb[3 * p + 1], b = rgb[3 * p + 2];
    if (channel == FrameChannel::kBmode) {
      out[p] = static_cast<std::uint8_t>((299 * r + 587 * g + 114 * b + 500) / 1000);  // BT.601 luminance, rounded
    } else {
      out[p] = static_cast<std::uint8_t>(std::max({r, g, b}) - std::min({r, g, b}));  // chroma
    }
  }
  return out;
}

}  // namespace brainshift
