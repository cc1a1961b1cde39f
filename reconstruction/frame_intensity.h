// One 8-bit intensity a pixel from colour ultrasound frames (issue 16).
//
// Video grabbers and PlusServer often send the scanner's screen as RGB, 3 x 8 bits a pixel.
// The reconstruction and the extraction read one intensity a pixel, so an RGB frame is
// mapped on arrival (and the frames are held as 8-bit, one byte a pixel):
//  - B-mode: the luminance of ITU-R BT.601, Y = (299 R + 587 G + 114 B) / 1000, rounded.
//    A grey frame sent as RGB (R = G = B) keeps its grey value exactly.
//  - Colour Doppler: the scanner draws the colour-flow map over the grey B-mode, red and
//    yellow for flow towards the probe, blue and cyan away. The chroma
//        C = max(R, G, B) - min(R, G, B)
//    is 0 on the grey B-mode underneath (R = G = B) and grows with the colour's saturation
//    and brightness, whichever the flow direction. C is used as a power Doppler intensity
//    (vessel where there is colour, maximum compounding); the direction of flow is dropped,
//    as power Doppler has none.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace brainshift {

enum class FrameChannel { kBmode, kDoppler };

// `pixels` RGB triplets (R, G, B interleaved, 3 * pixels bytes) -> one byte a pixel.
std::vector<std::uint8_t> intensity_from_rgb(const std::uint8_t* rgb, std::size_t pixels, FrameChannel channel);

}  // namespace brainshift
