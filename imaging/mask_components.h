// The largest connected component of a binary mask, on ITK's connected-component
// labelling (ConnectedComponentImageFilter, face connectivity: 6 neighbours) and
// RelabelComponentImageFilter (components sorted by size).
//
// The model domain (preop/model_domain.h) uses it to drop the islands that cutting the
// segmentation at the falx plane leaves: each one became its own tiny mesh component,
// which the mesher refined and the build then threw away (colin27 s1: 169 islands, 1185
// voxels, 11435 of 29119 tets and 1.6 of 767 cm^3 of the mesh).
#pragma once

#include "core/volume.h"

#include <cstdint>

namespace brainshift {

struct LargestComponent {
  Volume<std::uint8_t> mask;       // 1 on the largest component, 0 elsewhere
  std::int64_t components = 0;     // in the input
  std::int64_t removed_voxels = 0; // non-zero input voxels outside the largest component
};

// Throws std::invalid_argument when the mask has no non-zero voxel or is not a valid
// 3D volume.
LargestComponent largest_connected_component(const Volume<std::uint8_t>& mask);

}  // namespace brainshift
