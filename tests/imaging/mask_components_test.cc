#include "imaging/mask_components.h"

#include <catch2/catch.hpp>

using namespace brainshift;

namespace {

// A 12^3 mask at 1 mm with two cubes: 3^3 voxels at the corner, 2^3 voxels apart, and a
// voxel touching the big cube by an edge only (not a face).
Volume<std::uint8_t> two_cubes() {
  Volume<std::uint8_t> v = make_volume<std::uint8_t>({12, 12, 12}, {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}, 0);
  for (int k = 1; k <= 3; ++k)
    for (int j = 1; j <= 3; ++j)
      for (int i = 1; i <= 3; ++i) v.at(i, j, k) = 7;
  for (int k = 8; k <= 9; ++k)
    for (int j = 8; j <= 9; ++j)
      for (int i = 8; i <= 9; ++i) v.at(i, j, k) = 1;
  v.at(4, 4, 2) = 1;  // shares only the edge (4, 4, 1.5..2.5) with voxel (3, 3, 2)
  return v;
}

}  // namespace

TEST_CASE("the largest face-connected component is kept and the rest counted", "[mask_components]") {
  const LargestComponent c = largest_connected_component(two_cubes());
  CHECK(c.components == 3);
  CHECK(c.removed_voxels == 8 + 1);
  int kept = 0;
  for (std::uint8_t m : c.mask.voxels) kept += m;
  CHECK(kept == 27);
  CHECK(c.mask.at(2, 2, 2) == 1);
  CHECK(c.mask.at(8, 8, 8) == 0);
  CHECK(c.mask.at(4, 4, 2) == 0);
  CHECK(c.mask.X_ras_ijk == two_cubes().X_ras_ijk);
}

TEST_CASE("an empty mask has no component to keep", "[mask_components]") {
  const Volume<std::uint8_t> empty =
      make_volume<std::uint8_t>({4, 4, 4}, {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}, 0);
  CHECK_THROWS_WITH(largest_connected_component(empty), Catch::Contains("no voxel is set"));
}
