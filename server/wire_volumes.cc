#include "server/wire_volumes.h"

#include <cstring>
#include <stdexcept>

namespace brainshift::server {
namespace {

using protocol::ScalarType;

void check_geometry(const protocol::ImageVolume& image, const std::string& device, std::uint64_t max_voxels) {
  for (int a = 0; a < 3; ++a) {
    if (image.dims_ijk[a] <= 0) {
      throw std::invalid_argument("IMAGE '" + device + "' has size " + std::to_string(image.dims_ijk[a]) +
                                  " along axis " + std::to_string(a));
    }
  }
  if (image.voxel_count() > max_voxels) {
    throw std::invalid_argument("IMAGE '" + device + "' has " + std::to_string(image.voxel_count()) +
                                " voxels, more than the limit of " + std::to_string(max_voxels));
  }
  if (image.components != 1) {
    throw std::invalid_argument("IMAGE '" + device + "' has " + std::to_string(image.components) +
                                " components per voxel; a scalar volume (1) is expected");
  }
  if (image.voxels.size() != image.voxel_bytes()) {
    throw std::invalid_argument("IMAGE '" + device + "' carries " + std::to_string(image.voxels.size()) +
                                " voxel bytes instead of " + std::to_string(image.voxel_bytes()));
  }
}

template <typename Out, typename F>
void for_each_value(const protocol::ImageVolume& image, F&& f) {
  const std::size_t n = static_cast<std::size_t>(image.voxel_count());
  auto run = [&](auto tag) {
    using T = decltype(tag);
    for (std::size_t i = 0; i < n; ++i) {
      T v;
      std::memcpy(&v, image.voxels.data() + i * sizeof(T), sizeof(T));
      f(i, v);
    }
  };
  switch (image.scalar_type) {
    case ScalarType::kInt8: run(std::int8_t{}); break;
    case ScalarType::kUint8: run(std::uint8_t{}); break;
    case ScalarType::kInt16: run(std::int16_t{}); break;
    case ScalarType::kUint16: run(std::uint16_t{}); break;
    case ScalarType::kInt32: run(std::int32_t{}); break;
    case ScalarType::kUint32: run(std::uint32_t{}); break;
    case ScalarType::kFloat32: run(float{}); break;
    case ScalarType::kFloat64: run(double{}); break;
  }
}

template <typename T>
Volume<T> geometry_of(const protocol::ImageVolume& image) {
  Volume<T> v;
  v.size = image.dims_ijk;
  v.X_ras_ijk = image.X_ras_ijk;
  v.voxels.resize(static_cast<std::size_t>(image.voxel_count()));
  return v;
}

// An IMAGE body holding a volume's voxels as they are in memory (i fastest).
template <typename T>
protocol::ImageVolume image_of(const Volume<T>& volume, int components, ScalarType type) {
  protocol::ImageVolume image;
  image.dims_ijk = volume.size;
  image.components = components;
  image.scalar_type = type;
  image.X_ras_ijk = volume.X_ras_ijk;
  image.voxels.resize(volume.voxels.size() * sizeof(T));
  std::memcpy(image.voxels.data(), volume.voxels.data(), image.voxels.size());
  return image;
}

}  // namespace

ScalarVolume to_scalar_volume(const protocol::ImageVolume& image, const std::string& device, std::uint64_t max_voxels) {
  check_geometry(image, device, max_voxels);
  ScalarVolume v = geometry_of<float>(image);
  for_each_value<float>(image, [&](std::size_t i, auto value) { v.voxels[i] = static_cast<float>(value); });
  return v;
}

LabelVolume to_label_volume(const protocol::ImageVolume& image, const std::string& device, std::uint64_t max_voxels) {
  check_geometry(image, device, max_voxels);
  if (image.scalar_type == ScalarType::kFloat32 || image.scalar_type == ScalarType::kFloat64) {
    throw std::invalid_argument("IMAGE '" + device + "' has a floating-point scalar type; labels must be integers");
  }
  LabelVolume v = geometry_of<std::uint16_t>(image);
  for_each_value<std::uint16_t>(image, [&](std::size_t i, auto value) {
    const long long x = static_cast<long long>(value);
    if (x < 0 || x > 65535) {
      throw std::invalid_argument("IMAGE '" + device + "' has label " + std::to_string(x) + " at voxel " +
                                  std::to_string(i) + ", outside [0, 65535]");
    }
    v.voxels[i] = static_cast<std::uint16_t>(x);
  });
  return v;
}

protocol::ImageVolume from_scalar_volume(const ScalarVolume& volume) {
  return image_of(volume, 1, ScalarType::kFloat32);
}

protocol::ImageVolume from_label_volume(const LabelVolume& volume) {
  return image_of(volume, 1, ScalarType::kUint16);
}

protocol::ImageVolume from_vector_volume(const VectorVolume& volume) {
  return image_of(volume, 3, ScalarType::kFloat32);
}

protocol::PolyMesh skeleton_to_mesh(const SkeletonGraph& skeleton) {
  protocol::PolyMesh mesh;
  mesh.p_ras = skeleton.points_ras_mm;
  for (const auto& e : skeleton.edges) {
    mesh.lines.push_back({static_cast<std::uint32_t>(e[0]), static_cast<std::uint32_t>(e[1])});
  }
  if (!skeleton.radii_mm.empty()) {
    mesh.point_scalars.assign(skeleton.radii_mm.begin(), skeleton.radii_mm.end());
    mesh.scalars_name = "radius_mm";
  }
  return mesh;
}

SkeletonGraph mesh_to_skeleton(const protocol::PolyMesh& mesh, const std::string& device) {
  if (mesh.lines.empty()) throw std::invalid_argument("POLYDATA '" + device + "' has no lines (a skeleton is lines)");
  SkeletonGraph g;
  g.points_ras_mm = mesh.p_ras;
  for (const auto& line : mesh.lines) {
    for (std::size_t i = 1; i < line.size(); ++i) {
      g.edges.push_back({static_cast<int>(line[i - 1]), static_cast<int>(line[i])});
    }
  }
  g.radii_mm.assign(mesh.point_scalars.begin(), mesh.point_scalars.end());
  return g;
}

protocol::Matrix4 compose(const protocol::Matrix4& A, const protocol::Matrix4& B) {
  protocol::Matrix4 C{};
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      double s = 0;
      for (int k = 0; k < 4; ++k) s += A[r * 4 + k] * B[k * 4 + c];
      C[r * 4 + c] = s;
    }
  }
  return C;
}

}  // namespace brainshift::server
