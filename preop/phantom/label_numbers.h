// Label numbers of the phantom's label volume: the one place that defines them. Model
// building reads the same numbers from the configuration (labels.* keys) with these
// values as defaults, so a user's own case folder can use other numbers.
//
// Tissue labels (brain, tumor, cerebellum, brainstem) are voxels of the brain; the
// membrane labels (falx, tentorium) mark the dura sheets of §5.1.3 / §6.2.1 (Omega
// constraints): the falx is a one-voxel sheet in the interhemispheric fissure, the
// tentorium the one- or two-voxel layer between the cerebrum and the cerebellum. Every
// non-zero label lies inside the cranial cavity.
#pragma once

#include <cstdint>

namespace brainshift::phantom_labels {

inline constexpr std::uint16_t kBackground = 0;
inline constexpr std::uint16_t kBrain = 1;       // cerebrum (grey and white matter, CSF spaces inside)
inline constexpr std::uint16_t kTumor = 2;       // the synthetic tumor (stiffer, §7.2)
inline constexpr std::uint16_t kFalx = 3;        // falx cerebri (midline dura)
inline constexpr std::uint16_t kTentorium = 4;   // tentorium cerebelli
inline constexpr std::uint16_t kCerebellum = 5;
inline constexpr std::uint16_t kBrainstem = 6;

// True for the labels that are brain tissue (meshed), false for background and membranes.
inline constexpr bool is_tissue(std::uint16_t label) {
  return label == kBrain || label == kTumor || label == kCerebellum || label == kBrainstem;
}

}  // namespace brainshift::phantom_labels
