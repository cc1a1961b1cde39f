// Image update (§6.3): forward field, exact backward map, trilinear and label warps.
#include "intraop/image_update.h"

#include "core/procedural_mesh.h"
#include "intraop/tet_rasterizer.h"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

using namespace brainshift;

namespace {

// The rest mesh: box [-20, 20] x [-15, 15] x [-10, 10] mm of 5 mm Kuhn cells.
const Eigen::Vector3d kBoxLo(-20, -15, -10), kBoxHi(20, 15, 10);
TetMesh box_mesh() { return make_box_mesh(kBoxLo, kBoxHi - kBoxLo, 8, 6, 4); }

// How far p is inside the box (negative outside), mm.
double depth_in_box(const Eigen::Vector3d& p) { return std::min((p - kBoxLo).minCoeff(), (kBoxHi - p).minCoeff()); }

// An oblique, anisotropic grid (spacing 1.3, 1.1, 1.6 mm) centred on the origin that
// contains the box with a margin, so that the mesh crosses voxel rows at odd angles.
VoxelGrid oblique_grid() {
  const std::array<std::int64_t, 3> size{52, 56, 34};
  const Eigen::Matrix3d rotation =
      (Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(0.09, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Matrix3d linear = rotation * Eigen::Vector3d(1.3, 1.1, 1.6).asDiagonal();
  const Eigen::Vector3d half_extent(0.5 * (size[0] - 1), 0.5 * (size[1] - 1), 0.5 * (size[2] - 1));
  const Eigen::Vector3d origin = -linear * half_extent;
  std::array<double, 16> X{};
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) X[4 * r + c] = linear(r, c);
    X[4 * r + 3] = origin[r];
  }
  X[15] = 1;
  return VoxelGrid(size, X);
}

// An affine map p -> A p + t: the linear FE interpolation reproduces it exactly.
struct Affine {
  Eigen::Matrix3d A;
  Eigen::Vector3d t;
  Eigen::Vector3d operator()(const Eigen::Vector3d& p) const { return A * p + t; }
  Eigen::Vector3d inverse(const Eigen::Vector3d& y) const { return A.inverse() * (y - t); }
};
Affine test_affine() {
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.14, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  return {rotation * Eigen::Vector3d(1.06, 0.95, 1.03).asDiagonal(), Eigen::Vector3d(2.5, -3.0, 1.7)};
}

template <class Map>
Positions deform(const TetMesh& mesh, Map map) {
  Positions x(mesh.node_count(), 3);
  for (int n = 0; n < mesh.node_count(); ++n) x.row(n) = map(mesh.rest_positions_mm.row(n).transpose()).transpose();
  return x;
}

// f(p) = g . p + c: linear, so trilinear interpolation of its samples is exact.
const Eigen::Vector3d kGradient(0.5, -0.3, 0.2);
float linear_intensity(const Eigen::Vector3d& p) { return static_cast<float>(kGradient.dot(p) + 100.0); }

template <typename T, typename F>
Volume<T> sampled(const VoxelGrid& grid, F f) {
  Volume<T> v = make_volume<T>(grid.size(), grid.X_ras_ijk_row_major());
  for (std::int64_t k = 0; k < grid.size()[2]; ++k)
    for (std::int64_t j = 0; j < grid.size()[1]; ++j)
      for (std::int64_t i = 0; i < grid.size()[0]; ++i)
        v.at(i, j, k) = f(i, j, k, grid.ras_of_index(Eigen::Vector3d(i, j, k)));
  return v;
}

// X(y) of mapped voxel v, RAS mm, from the map's per-tet affine maps.
Eigen::Vector3d source_ras(const BackwardMap& map, const VoxelGrid& grid, std::int64_t v) {
  const auto& n = grid.size();
  return grid.ras_of_index(map.source_index(v % n[0], (v / n[0]) % n[1], v / (n[0] * n[1])));
}

// Margin (mm) within which a voxel centre counts as on a mesh boundary and is not checked.
constexpr double kBoundaryMargin = 1e-6;

}  // namespace

TEST_CASE("voxel centres on shared faces, edges and vertices are found, lowest tet first", "[image_update]") {
  // 1 mm axis-aligned grid whose voxel centres are the 2 mm mesh's nodes and lie on its
  // faces: every centre of the closed box [0, 10]^3 is visited, by its tets in
  // increasing order, and no centre outside it.
  const TetMesh mesh = make_box_mesh(Eigen::Vector3d::Zero(), Eigen::Vector3d(10, 10, 10), 5, 5, 5);
  std::array<double, 16> X{1, 0, 0, -3, 0, 1, 0, -3, 0, 0, 1, -3, 0, 0, 0, 1};
  const VoxelGrid grid({17, 17, 17}, X);
  // Per-voxel records: each voxel is visited by one thread only, so no locking.
  std::vector<int> visits(grid.voxel_count(), 0), last_tet(grid.voxel_count(), -1);
  std::vector<char> out_of_order(grid.voxel_count(), 0), bad_weights(grid.voxel_count(), 0);
  TetRasterPlan(mesh.tets, mesh.rest_positions_mm, grid).rasterize(2, [&](const RasterHit& hit) {
    ++visits[hit.voxel];
    out_of_order[hit.voxel] |= hit.tet <= last_tet[hit.voxel];
    last_tet[hit.voxel] = hit.tet;
    const Eigen::Vector4d w = hit.weights();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
    for (int m = 0; m < 4; ++m) p += w[m] * mesh.rest_positions_mm.row(mesh.tets(hit.tet, m)).transpose();
    bad_weights[hit.voxel] |= w.minCoeff() < -1e-9 || std::abs(w.sum() - 1) > 1e-12 ||
                              (p - grid.ras_of_index(Eigen::Vector3d(hit.i, hit.j, hit.k))).norm() > 1e-12;
  });
  CHECK(std::count(out_of_order.begin(), out_of_order.end(), 1) == 0);
  CHECK(std::count(bad_weights.begin(), bad_weights.end(), 1) == 0);
  std::int64_t shared = 0;
  for (std::int64_t v = 0; v < grid.voxel_count(); ++v) {
    const std::int64_t i = v % 17, j = (v / 17) % 17, k = v / 289;
    const bool in_box = i >= 3 && i <= 13 && j >= 3 && j <= 13 && k >= 3 && k <= 13;
    REQUIRE((visits[v] > 0) == in_box);
    shared += visits[v] > 1;
  }
  CHECK(shared > 1000);  // most centres are nodes or on shared faces: the tie rule is exercised
}

TEST_CASE("forward field of an affine deformation is the affine displacement inside the mesh, 0 outside",
          "[image_update]") {
  const TetMesh mesh = box_mesh();
  const Affine affine = test_affine();
  const VoxelGrid grid = oblique_grid();
  const ForwardDisplacementField field = forward_displacement_field(mesh, deform(mesh, affine), grid);
  std::int64_t inside = 0, outside = 0;
  double max_error_mm = 0;
  for (std::int64_t v = 0; v < grid.voxel_count(); ++v) {
    const Eigen::Vector3d ijk(v % grid.size()[0], (v / grid.size()[0]) % grid.size()[1],
                              v / (grid.size()[0] * grid.size()[1]));
    const Eigen::Vector3d x = grid.ras_of_index(ijk);
    const auto& u = field.displacement_mm.voxels[v];
    const Eigen::Vector3d u_mm(u[0], u[1], u[2]);
    const double depth = depth_in_box(x);
    if (depth > kBoundaryMargin) {
      ++inside;
      REQUIRE(field.inside.voxels[v] == 1);
      max_error_mm = std::max(max_error_mm, (u_mm - (affine(x) - x)).norm());
    } else if (depth < -kBoundaryMargin) {
      ++outside;
      REQUIRE(field.inside.voxels[v] == 0);
      REQUIRE(u_mm.norm() == 0.0);
    }
  }
  REQUIRE(inside > 1000);
  REQUIRE(outside > 1000);
  // Float storage of displacements of at most ~10 mm: 1e-6 relative.
  CHECK(max_error_mm < 1e-4);
  std::int64_t flagged = 0;
  for (auto f : field.inside.voxels) flagged += f;
  CHECK(flagged == field.inside_count);
}

TEST_CASE("a resampled grid covers the same box with the asked spacing along the same axes", "[image_update]") {
  const VoxelGrid fine = oblique_grid();
  const VoxelGrid coarse = resampled_grid(fine, 3.0);
  CHECK((coarse.ras_of_index(Eigen::Vector3d::Zero()) - fine.ras_of_index(Eigen::Vector3d::Zero())).norm() < 1e-9);
  for (int a = 0; a < 3; ++a) {
    const Eigen::Vector3d axis_fine = fine.X_ras_ijk().col(a).head<3>(), axis_coarse = coarse.X_ras_ijk().col(a).head<3>();
    CHECK(axis_coarse.norm() == Approx(3.0));
    CHECK(axis_coarse.normalized().dot(axis_fine.normalized()) == Approx(1.0));
    // The last coarse centre is at or just beyond the last fine one along the axis.
    const double fine_extent = double(fine.size()[a] - 1) * axis_fine.norm();
    const double coarse_extent = double(coarse.size()[a] - 1) * 3.0;
    CHECK(coarse_extent >= fine_extent - 1e-9);
    CHECK(coarse_extent < fine_extent + 3.0);
  }
  CHECK_THROWS_WITH(resampled_grid(fine, 0.0), Catch::Contains("spacing 0"));
}

TEST_CASE("a coarse field extended beyond the mesh samples the affine displacement near the surface", "[image_update]") {
  const TetMesh mesh = box_mesh();
  const Affine affine = test_affine();
  const VoxelGrid fine = oblique_grid();
  const VoxelGrid coarse = resampled_grid(fine, 3.0);
  const ForwardDisplacementField plain = forward_displacement_field(mesh, deform(mesh, affine), coarse);
  ForwardDisplacementField extended = plain;
  extend_outside(extended, 2);
  CHECK(extended.inside.voxels == plain.inside.voxels);
  std::int64_t valued_outside = 0;
  for (std::size_t v = 0; v < plain.inside.voxels.size(); ++v) {
    if (plain.inside.voxels[v]) {
      CHECK(extended.displacement_mm.voxels[v] == plain.displacement_mm.voxels[v]);
    } else {
      const auto& u = extended.displacement_mm.voxels[v];
      valued_outside += u[0] != 0 || u[1] != 0 || u[2] != 0;
    }
  }
  CHECK(valued_outside > 0);
  // At the fine voxel centres inside the box: the zeros outside spoil the plain field near
  // the surface; the extension continues the motion (its values are means of neighbours,
  // within a few voxels of exact for an affine field).
  double plain_error = 0, extended_error = 0;
  for (std::int64_t v = 0; v < fine.voxel_count(); ++v) {
    const Eigen::Vector3d x = fine.ras_of_index(Eigen::Vector3d(double(v % fine.size()[0]),
                                                                double((v / fine.size()[0]) % fine.size()[1]),
                                                                double(v / (fine.size()[0] * fine.size()[1]))));
    if (depth_in_box(x) <= kBoundaryMargin) continue;
    const auto a = sample_trilinear(plain.displacement_mm, coarse, x);
    const auto b = sample_trilinear(extended.displacement_mm, coarse, x);
    REQUIRE(a);
    REQUIRE(b);
    const Eigen::Vector3d u = affine(x) - x;
    plain_error = std::max(plain_error, (*a - u).norm());
    extended_error = std::max(extended_error, (*b - u).norm());
  }
  CAPTURE(plain_error, extended_error);
  CHECK(plain_error > 1.0);
  CHECK(extended_error < 0.2 * plain_error);
}

TEST_CASE("warped image of an affine deformation matches the analytically warped image", "[image_update]") {
  const TetMesh mesh = box_mesh();
  const Affine affine = test_affine();
  const VoxelGrid grid = oblique_grid();
  const ScalarVolume preop =
      sampled<float>(grid, [](auto, auto, auto, const Eigen::Vector3d& p) { return linear_intensity(p); });
  const float background = -7.0f;
  const BackwardMap map = backward_map(mesh, deform(mesh, affine), grid);
  const ScalarVolume warped = warp_scalar(preop, map, background);
  const VectorVolume backward = backward_displacement_field(map);
  std::int64_t mapped = 0, vacated = 0, unchanged = 0;
  double max_position_error_mm = 0, max_offset_error_mm = 0, max_intensity_error = 0;
  for (std::int64_t v = 0; v < grid.voxel_count(); ++v) {
    const Eigen::Vector3d ijk(v % grid.size()[0], (v / grid.size()[0]) % grid.size()[1],
                              v / (grid.size()[0] * grid.size()[1]));
    const Eigen::Vector3d y = grid.ras_of_index(ijk);
    const Eigen::Vector3d x_true = affine.inverse(y);  // the preop point now at y
    const double depth_deformed = depth_in_box(x_true);
    const double depth_rest = depth_in_box(y);
    const auto status = map.status(v);
    if (depth_deformed > kBoundaryMargin) {
      ++mapped;
      REQUIRE(status == BackwardStatus::kMapped);
      max_position_error_mm = std::max(max_position_error_mm, (source_ras(map, grid, v) - x_true).norm());
      const auto& o = backward.voxels[v];
      max_offset_error_mm = std::max(max_offset_error_mm, (y + Eigen::Vector3d(o[0], o[1], o[2]) - x_true).norm());
      max_intensity_error =
          std::max(max_intensity_error, std::abs(double(warped.voxels[v]) - linear_intensity(x_true)));
    } else if (depth_deformed < -kBoundaryMargin && depth_rest > kBoundaryMargin) {
      ++vacated;
      REQUIRE(status == BackwardStatus::kVacated);
      REQUIRE(warped.voxels[v] == background);
    } else if (depth_deformed < -kBoundaryMargin && depth_rest < -kBoundaryMargin) {
      ++unchanged;
      REQUIRE(status == BackwardStatus::kOutsideModel);
      REQUIRE(warped.voxels[v] == preop.voxels[v]);
      REQUIRE(backward.voxels[v] == std::array<float, 3>{0, 0, 0});
    }
  }
  REQUIRE(mapped > 1000);
  REQUIRE(vacated > 100);
  REQUIRE(unchanged > 1000);
  CHECK(map.vacated_count >= vacated);
  // Positions: round-off of double affine maps (1e-12 mm); the exported field is float,
  // offsets of ~10 mm (1e-6 relative). Intensities ~100 in float (1e-5 relative)
  // interpolated from float samples: 1e-3 absolute.
  CHECK(max_position_error_mm < 1e-9);
  CHECK(max_offset_error_mm < 1e-4);
  CHECK(max_intensity_error < 1e-3);
}

TEST_CASE("a volume on its own grid (not the MRI's) is warped through the backward map on that grid",
          "[image_update]") {
  // An MRA-like volume on a coarser axis-aligned 2 mm grid, offset by half a voxel.
  const TetMesh mesh = box_mesh();
  const Affine affine = test_affine();
  const VoxelGrid grid({30, 26, 20}, {2, 0, 0, -29, 0, 2, 0, -25, 0, 0, 2, -19, 0, 0, 0, 1});
  const ScalarVolume mra =
      sampled<float>(grid, [](auto, auto, auto, const Eigen::Vector3d& p) { return linear_intensity(p); });
  const ScalarVolume warped = warp_scalar(mra, mesh, deform(mesh, affine), -1.0f);
  REQUIRE(VoxelGrid(warped).matches(mra));
  std::int64_t checked = 0;
  for (std::int64_t v = 0; v < grid.voxel_count(); ++v) {
    const Eigen::Vector3d ijk(v % grid.size()[0], (v / grid.size()[0]) % grid.size()[1],
                              v / (grid.size()[0] * grid.size()[1]));
    const Eigen::Vector3d x_true = affine.inverse(grid.ras_of_index(ijk));
    if (depth_in_box(x_true) <= kBoundaryMargin) continue;
    CHECK(warped.voxels[v] == Approx(linear_intensity(x_true)).margin(1e-3));
    ++checked;
  }
  REQUIRE(checked > 500);
}

namespace {
// A smooth non-affine deformation: u(x) = a sin(x . k / L) per axis, |grad u| <= 0.2, so
// no tet inverts.
Eigen::Vector3d wave(const Eigen::Vector3d& x) {
  return x + 3.0 * Eigen::Vector3d(std::sin(x.y() / 15.0), std::sin(x.z() / 15.0 + 0.3), std::sin(x.x() / 15.0 + 1.0));
}
}  // namespace

TEST_CASE("the backward map inverts the sampled forward field within a voxel", "[image_update]") {
  const TetMesh mesh = box_mesh();
  const VoxelGrid grid = oblique_grid();
  const Positions deformed = deform(mesh, wave);
  const ForwardDisplacementField field = forward_displacement_field(mesh, deformed, grid);
  const BackwardMap map = backward_map(mesh, deformed, grid);
  // Error budget: the field is piecewise linear in the tets and sampled trilinearly on
  // voxels of <= 1.6 mm; with |u''| <= 3/15^2 mm^-1 the interpolation errors are
  // ~ h^2/8 |u''| ~ 0.04 mm (voxel) to 0.13 mm (8.7 mm tet diagonals), far below the
  // 1.1 mm smallest spacing this test demands.
  double max_error_mm = 0;
  std::int64_t checked = 0;
  for (std::int64_t v = 0; v < grid.voxel_count(); ++v) {
    if (map.status(v) != BackwardStatus::kMapped) continue;
    const Eigen::Vector3d ijk(v % grid.size()[0], (v / grid.size()[0]) % grid.size()[1],
                              v / (grid.size()[0] * grid.size()[1]));
    const Eigen::Vector3d y = grid.ras_of_index(ijk);
    const Eigen::Vector3d x = source_ras(map, grid, v);
    if (depth_in_box(x) < 3.0) continue;  // all 8 voxels around x inside the mesh
    const auto u = sample_trilinear(field.displacement_mm, grid, x);
    REQUIRE(u);
    max_error_mm = std::max(max_error_mm, (x + *u - y).norm());
    ++checked;
  }
  REQUIRE(checked > 1000);
  CAPTURE(max_error_mm);
  CHECK(max_error_mm < 1.1);
  CHECK(max_error_mm < 0.2);  // the estimate above
}

TEST_CASE("identity deformation leaves every image bit for bit unchanged", "[image_update]") {
  const TetMesh mesh = box_mesh();
  const VoxelGrid grid = oblique_grid();
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> noise(0.0f, 1000.0f);
  const ScalarVolume preop = sampled<float>(grid, [&](auto, auto, auto, const Eigen::Vector3d&) { return noise(rng); });
  const LabelVolume labels =
      sampled<std::uint16_t>(grid, [](std::int64_t i, std::int64_t j, std::int64_t k, const Eigen::Vector3d&) {
        return static_cast<std::uint16_t>((i + 3 * j + 7 * k) % 5);
      });
  const BackwardMap map = backward_map(mesh, mesh.rest_positions_mm, grid);
  CHECK(map.vacated_count == 0);
  REQUIRE(map.mapped_count > 1000);
  CHECK(warp_scalar(preop, map, -1.0f).voxels == preop.voxels);
  CHECK(warp_labels(labels, map, 99).voxels == labels.voxels);
  const ForwardDisplacementField field = forward_displacement_field(mesh, mesh.rest_positions_mm, grid);
  for (const auto& u : field.displacement_mm.voxels) REQUIRE((u[0] == 0 && u[1] == 0 && u[2] == 0));
}

TEST_CASE("warped labels are never interpolated: each is the nearest preop voxel's label", "[image_update]") {
  const TetMesh mesh = box_mesh();
  const Affine affine = test_affine();
  const VoxelGrid grid = oblique_grid();
  const std::set<std::uint16_t> values{3, 17, 40};
  const LabelVolume labels =
      sampled<std::uint16_t>(grid, [](std::int64_t i, std::int64_t j, std::int64_t k, const Eigen::Vector3d&) {
        static constexpr std::uint16_t kLabels[3] = {3, 17, 40};
        return kLabels[(i / 3 + j / 4 + k / 2) % 3];
      });
  const std::uint16_t background = 0;
  const BackwardMap map = backward_map(mesh, deform(mesh, affine), grid);
  const LabelVolume warped = warp_labels(labels, map, background);
  std::int64_t checked = 0;
  for (std::int64_t v = 0; v < grid.voxel_count(); ++v) {
    const std::uint16_t w = warped.voxels[v];
    REQUIRE((w == background || values.count(w) == 1));
    if (map.status(v) != BackwardStatus::kMapped) continue;
    const Eigen::Vector3d ijk(v % grid.size()[0], (v / grid.size()[0]) % grid.size()[1],
                              v / (grid.size()[0] * grid.size()[1]));
    const Eigen::Vector3d q = grid.index_of_ras(affine.inverse(grid.ras_of_index(ijk)));
    const Eigen::Vector3d frac = q - q.array().floor().matrix();
    if ((frac.array() - 0.5).abs().minCoeff() < 1e-3) continue;  // a rounding tie: either neighbour is right
    const Eigen::Vector3d nearest = q.array().round();
    REQUIRE(w == labels.at(std::int64_t(nearest[0]), std::int64_t(nearest[1]), std::int64_t(nearest[2])));
    ++checked;
  }
  REQUIRE(checked > 1000);
}

TEST_CASE("overlapping inverted deformed tets: each voxel takes the lowest-index tet that contains it",
          "[image_update]") {
  // A 2 x 2 x 2-cell box whose centre node is pushed through a face: tets around it invert
  // and overlap others. Reference: a brute-force loop over all tets per voxel.
  TetMesh mesh = make_box_mesh(Eigen::Vector3d::Zero(), Eigen::Vector3d(20, 20, 20), 2, 2, 2);
  Positions deformed = mesh.rest_positions_mm;
  int centre = -1;
  for (int n = 0; n < mesh.node_count(); ++n) {
    if ((mesh.rest_positions_mm.row(n) - Eigen::RowVector3d(10, 10, 10)).norm() < 1e-9) centre = n;
  }
  REQUIRE(centre >= 0);
  deformed.row(centre) << 13, 8, 27;  // beyond the top face z = 20
  int inverted = 0;
  for (int t = 0; t < mesh.tet_count(); ++t) inverted += mesh.signed_volume(t, deformed) < 0;
  REQUIRE(inverted > 0);
  // 0.73 mm voxels offset by an irrational-looking amount: no centre lies on a face.
  const VoxelGrid grid({40, 40, 45}, {0.73, 0, 0, -2.113, 0, 0.73, 0, -2.071, 0, 0, 0.73, -2.037, 0, 0, 0, 1});
  const BackwardMap map = backward_map(mesh, deformed, grid);
  std::int64_t overlapped = 0, checked = 0;
  for (std::int64_t v = 0; v < grid.voxel_count(); ++v) {
    const auto& n = grid.size();
    const Eigen::Vector3d y = grid.ras_of_index(Eigen::Vector3d(v % n[0], (v / n[0]) % n[1], v / (n[0] * n[1])));
    int first = -1, containing = 0;
    bool ambiguous = false;
    for (int t = 0; t < mesh.tet_count(); ++t) {
      Eigen::Matrix3d e;
      const Eigen::Vector3d a = deformed.row(mesh.tets(t, 0)).transpose();
      for (int m = 1; m < 4; ++m) e.col(m - 1) = deformed.row(mesh.tets(t, m)).transpose() - a;
      const Eigen::Vector3d b123 = e.inverse() * (y - a);
      const double min_w = std::min(1.0 - b123.sum(), b123.minCoeff());
      ambiguous = ambiguous || std::abs(min_w) < 1e-6;
      if (min_w >= 0) {
        ++containing;
        if (first < 0) first = t;
      }
    }
    if (ambiguous) continue;
    ++checked;
    overlapped += containing > 1;
    if (first >= 0) {
      REQUIRE(map.source_tet.voxels[v] == first);
    } else {
      REQUIRE(map.source_tet.voxels[v] < 0);
    }
  }
  REQUIRE(checked > 50000);
  CHECK(overlapped > 100);  // the overlap rule was exercised
}

TEST_CASE("image update results do not depend on the thread count", "[image_update]") {
  const TetMesh mesh = box_mesh();
  const VoxelGrid grid = oblique_grid();
  const Positions deformed = deform(mesh, wave);
  const ScalarVolume preop = sampled<float>(grid, [](auto, auto, auto, const Eigen::Vector3d& p) {
    return static_cast<float>(std::sin(p.x() / 7.0) * std::cos(p.y() / 5.0) + p.z());
  });
  const BackwardMap one = backward_map(mesh, deformed, grid, {.thread_count = 1});
  const BackwardMap three = backward_map(mesh, deformed, grid, {.thread_count = 3});
  CHECK(one.source_tet.voxels == three.source_tet.voxels);
  CHECK(one.source_index_of_index == three.source_index_of_index);
  CHECK(backward_displacement_field(one, {.thread_count = 1}).voxels ==
        backward_displacement_field(one, {.thread_count = 3}).voxels);
  CHECK(warp_scalar(preop, one, 0.0f, {.thread_count = 1}).voxels ==
        warp_scalar(preop, one, 0.0f, {.thread_count = 3}).voxels);
  CHECK(forward_displacement_field(mesh, deformed, grid, {.thread_count = 1}).displacement_mm.voxels ==
        forward_displacement_field(mesh, deformed, grid, {.thread_count = 3}).displacement_mm.voxels);
}

TEST_CASE("image update refuses mismatched inputs, naming them", "[image_update]") {
  const TetMesh mesh = box_mesh();
  const VoxelGrid grid = oblique_grid();
  const Positions too_few = mesh.rest_positions_mm.topRows(5);
  CHECK_THROWS_WITH(backward_map(mesh, too_few, grid),
                    Catch::Contains("5 deformed positions") && Catch::Contains(std::to_string(mesh.node_count())));
  CHECK_THROWS_WITH(forward_displacement_field(mesh, mesh.rest_positions_mm, grid, {.thread_count = -2}),
                    Catch::Contains("thread_count -2"));
  const BackwardMap map = backward_map(mesh, mesh.rest_positions_mm, grid);
  ScalarVolume other = make_volume<float>({10, 11, 12}, grid.X_ras_ijk_row_major());
  CHECK_THROWS_WITH(warp_scalar(other, map), Catch::Contains("10 x 11 x 12") && Catch::Contains("own grid"));
  ScalarVolume truncated = make_volume<float>(grid.size(), grid.X_ras_ijk_row_major());
  truncated.voxels.pop_back();
  CHECK_THROWS_WITH(warp_scalar(truncated, map), Catch::Contains("warp_scalar holds"));
  CHECK_THROWS_WITH(VoxelGrid({4, 0, 4}, grid.X_ras_ijk_row_major()), Catch::Contains("size[1] = 0"));
  CHECK_THROWS_WITH(VoxelGrid({4, 4, 4}, {1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}),
                    Catch::Contains("singular"));
}
