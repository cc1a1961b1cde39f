// Conversions between the wire's plain types (protocol/image_volume.h, poly_mesh.h) and the
// pipeline's (core/volume.h, core/skeleton_graph.h). Both keep voxels i-fastest and a
// row-major RAS X_ras_ijk, so only the scalar type changes. Input checks name the device:
//   to_scalar_volume  1 component, any scalar type -> float (MRI, MRA, Doppler, B-mode)
//   to_label_volume   1 component, integer type, values in [0, 65535] -> uint16 (LABELS)
//   from_scalar_volume / from_label_volume  float32 / uint16 IMAGE
//   from_vector_volume  3-component float32 IMAGE (displacement field, RAS mm)
// A volume with a zero dimension or more than `max_voxels` voxels is refused.
// Every error is std::invalid_argument.
#pragma once

#include <cstdint>
#include <string>

#include "core/skeleton_graph.h"
#include "core/volume.h"
#include "protocol/image_volume.h"
#include "protocol/poly_mesh.h"

namespace brainshift::server {

inline constexpr std::uint64_t kDefaultMaxVoxels = 1ull << 28;  // 268 M voxels (1 GiB of float)

ScalarVolume to_scalar_volume(const protocol::ImageVolume& image, const std::string& device,
                              std::uint64_t max_voxels = kDefaultMaxVoxels);
LabelVolume to_label_volume(const protocol::ImageVolume& image, const std::string& device,
                            std::uint64_t max_voxels = kDefaultMaxVoxels);

protocol::ImageVolume from_scalar_volume(const ScalarVolume& volume);
protocol::ImageVolume from_label_volume(const LabelVolume& volume);  // uint16 IMAGE
protocol::ImageVolume from_vector_volume(const VectorVolume& volume);

// A skeleton's edges as two-point lines (radii as point scalars "radius_mm"), and back:
// every polyline of n points gives n - 1 edges; point scalars become radii.
protocol::PolyMesh skeleton_to_mesh(const SkeletonGraph& skeleton);
SkeletonGraph mesh_to_skeleton(const protocol::PolyMesh& mesh, const std::string& device);

// Composes an IMAGE matrix given in a tracked device's frame with that device's pose:
// X_ras_ijk = X_ras_device * X_device_ijk (row-major 4x4 products).
protocol::Matrix4 compose(const protocol::Matrix4& X_ras_device, const protocol::Matrix4& X_device_ijk);

}  // namespace brainshift::server
