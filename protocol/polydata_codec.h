// POLYDATA <-> PolyMesh (polydata.md): brain surfaces and vessel skeletons.
//
// Content: 10 uint32 (NPOINTS, NVERTICES, SIZE_VERTICES, NLINES, SIZE_LINES, NPOLYGONS,
// SIZE_POLYGONS, NTRIANGLE_STRIPS, SIZE_TRIANGLE_STRIPS, NATTRIBUTES), float32 points xyz,
// then the vertex, line, polygon and strip cell arrays (each cell: uint32 N, N indices; SIZE_*
// in bytes), then per attribute uint8 type (0x00 point scalars ... 0x14 cell RGBA), uint8
// components, uint32 count; then the NUL-terminated names padded to an even length; then
// float32 data. Points are RAS mm. Encoding writes points, lines, triangles (as polygons) and
// point scalars. Decoding bounds-checks every count and index (coded here, not by the 1.11
// library, whose POLYDATA reader trusts the cell sizes), triangulates polygons (fan) and
// strips, keeps the first 1-component point-scalar attribute, reads past other attributes,
// and refuses VERTICES cells and polygons of fewer than 3 points.
#pragma once

#include "protocol/frame.h"
#include "protocol/poly_mesh.h"

namespace brainshift::protocol {

WireMessage encode_polydata(const PolyMesh& mesh, const Envelope& envelope);
PolyMesh decode_polydata(const Frame& frame);

}  // namespace brainshift::protocol
