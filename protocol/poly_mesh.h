// PolyMesh: a plain surface mesh or vessel skeleton as the protocol hands it to the engine.
//
// Points are patient RAS millimetres. `lines` are polylines (a vessel skeleton branch is one
// line of point indices); `triangles` index three points each, counter-clockwise seen from
// outside. `point_scalars`, if not empty, holds one value per point (e.g. vessel radius in
// mm) under the name `scalars_name`. On the wire this is POLYDATA (points as float32).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace brainshift::protocol {

struct PolyMesh {
  std::vector<std::array<double, 3>> p_ras;               // mm
  std::vector<std::vector<std::uint32_t>> lines;          // polylines, point indices
  std::vector<std::array<std::uint32_t, 3>> triangles;    // point indices
  std::vector<float> point_scalars;                       // empty or one per point
  std::string scalars_name;                               // attribute name on the wire
};

}  // namespace brainshift::protocol
