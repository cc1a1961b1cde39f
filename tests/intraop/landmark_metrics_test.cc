// Landmark and structure metrics (Tables 1, 5, 6; §7.2, §8.3).
#include "intraop/landmark_metrics.h"

#include "intraop/ground_truth.h"

#include "core/procedural_mesh.h"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <unistd.h>

using namespace brainshift;

namespace {

// A smooth non-rigid "brain shift": a Gaussian sag plus a twist (mm).
Eigen::Vector3d true_shift(const Eigen::Vector3d& x) {
  const double sag = 6.0 * std::exp(-(x - Eigen::Vector3d(10, 0, 30)).squaredNorm() / (2 * 20.0 * 20.0));
  return Eigen::Vector3d(0.05 * x.y(), -0.05 * x.x(), -sag);
}

Positions random_points(int count, double half_extent_mm, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-half_extent_mm, half_extent_mm);
  Positions p(count, 3);
  for (int i = 0; i < count; ++i) p.row(i) << u(rng), u(rng), u(rng);
  return p;
}

}  // namespace

TEST_CASE("distance statistics are mean, sample sd and max", "[landmarks]") {
  // {3, 4, 5}: mean 4, squared deviations 1 + 0 + 1 over n - 1 = 2 -> sd 1, max 5.
  const DistanceStats s = distance_stats({3, 4, 5});
  CHECK(s.count == 3);
  CHECK(s.mean_mm == Approx(4.0));
  CHECK(s.sd_mm == Approx(1.0));
  CHECK(s.max_mm == 5.0);
  CHECK(distance_stats({2.5}).sd_mm == 0.0);
  CHECK_THROWS_WITH(distance_stats({}), Catch::Contains("empty"));
  CHECK_THROWS_WITH(distance_stats({1.0, -2.0}), Catch::Contains("distance 1 is -2"));
  // 4 mm before, 1 mm after: three quarters of the shift corrected.
  CHECK(percent_shift_corrected(4.0, 1.0) == Approx(75.0));
  CHECK_THROWS_WITH(percent_shift_corrected(0.0, 1.0), Catch::Contains("no shift"));
}

TEST_CASE("a forward field equal to the truth scores 0 mm and 100%", "[landmarks]") {
  const Positions preop = random_points(40, 50, 3);
  const Positions truth = map_points(preop, true_shift);
  const LandmarkComparison c = compare_landmarks(preop, truth, map_points(preop, true_shift));
  REQUIRE(c.before.mean_mm > 1.0);  // there is a shift to correct
  CHECK(c.after.max_mm == 0.0);
  CHECK(c.percent_shift_corrected == 100.0);
  // The before distances are |u(x)| themselves.
  for (int i = 0; i < preop.rows(); ++i) {
    CHECK(c.before_mm[i] == Approx(true_shift(preop.row(i).transpose()).norm()).epsilon(1e-12));
  }
  // The shift is not rigid: the best rigid motion leaves a residual.
  CHECK(c.best_rigid_residual.count == 40);
  CHECK(c.best_rigid_residual.mean_mm > 0.1);
}

TEST_CASE("a forward field off the truth by a constant offset scores that offset", "[landmarks]") {
  const Positions preop = random_points(25, 50, 5);
  const Positions truth = map_points(preop, true_shift);
  const Eigen::Vector3d offset(0.6, -1.2, 0.4);  // |offset| = 1.4 mm
  const Positions mapped =
      map_points(preop, [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return true_shift(x) + offset; });
  const LandmarkComparison c = compare_landmarks(preop, truth, mapped);
  CHECK(c.after.mean_mm == Approx(offset.norm()).epsilon(1e-12));
  CHECK(c.after.max_mm == Approx(offset.norm()).epsilon(1e-12));
  CHECK(c.after.sd_mm == Approx(0.0).margin(1e-12));
  CHECK(c.percent_shift_corrected == Approx(100.0 * (1.0 - offset.norm() / c.before.mean_mm)));
}

TEST_CASE("landmarks mapped through a sampled field or the mesh follow the field", "[landmarks]") {
  // u(x) = G x + t is linear, so trilinear sampling and FE interpolation are both exact.
  Eigen::Matrix3d G;
  G << 0.02, -0.05, 0.01, 0.04, 0.0, -0.03, 0.01, 0.02, 0.03;
  const Eigen::Vector3d t(1.0, -2.0, 3.0);
  auto u = [&](const Eigen::Vector3d& x) -> Eigen::Vector3d { return G * x + t; };
  const std::array<double, 16> X{1.5, 0, 0, -30, 0, 1.5, 0, -30, 0, 0, 2.0, -40, 0, 0, 0, 1};
  VectorVolume field = make_volume<std::array<float, 3>>({41, 41, 41}, X);
  for (std::int64_t k = 0; k < 41; ++k)
    for (std::int64_t j = 0; j < 41; ++j)
      for (std::int64_t i = 0; i < 41; ++i) {
        const auto p = field.ras_of_index(double(i), double(j), double(k));
        const Eigen::Vector3d v = u(Eigen::Vector3d(p[0], p[1], p[2]));
        field.at(i, j, k) = {float(v[0]), float(v[1]), float(v[2])};
      }
  const Positions preop = random_points(30, 25, 9);
  const Positions expected = map_points(preop, u);
  // Float samples of ~5 mm displacements: 1e-5 mm.
  CHECK((map_points(preop, field) - expected).cwiseAbs().maxCoeff() < 1e-5);

  const TetMesh mesh = make_box_mesh(Eigen::Vector3d(-30, -30, -30), Eigen::Vector3d(60, 60, 60), 6, 6, 6);
  const Positions deformed = map_points(mesh.rest_positions_mm, u);
  CHECK((map_points(preop, mesh, deformed) - expected).cwiseAbs().maxCoeff() < 1e-10);

  Positions outside = preop;
  outside.row(7) << 100, 0, 0;
  CHECK_THROWS_WITH(map_points(outside, field), Catch::Contains("landmark 7 at (100") && Catch::Contains("outside"));
}

TEST_CASE("compare_landmarks refuses lists that do not pair by row", "[landmarks]") {
  const Positions a = random_points(5, 10, 1);
  const Positions b = random_points(4, 10, 2);
  CHECK_THROWS_WITH(compare_landmarks(a, b, a), Catch::Contains("5 points") && Catch::Contains("4"));
}

TEST_CASE("closest-point pairing keeps one query point per reference point, the closest", "[landmarks][table6]") {
  // Reference: 20 points 10 mm apart on a line. Query: each reference point + 0.5 mm
  // along y (their own nearest), and 10 more at + 2 mm along y next to the first 10
  // (the same nearest reference point, farther): those lose.
  Positions reference(20, 3), query(30, 3);
  for (int r = 0; r < 20; ++r) reference.row(r) << 10.0 * r, 0, 0;
  for (int r = 0; r < 20; ++r) query.row(r) = reference.row(r) + Eigen::RowVector3d(0, 0.5, 0);
  for (int r = 0; r < 10; ++r) query.row(20 + r) = reference.row(r) + Eigen::RowVector3d(0, 2.0, 0);
  const StructurePairing p = closest_point_unique_pairing(query, reference);
  CHECK(p.stats.count == 20);
  CHECK(p.percent_associated == Approx(100.0 * 20 / 30));
  CHECK(p.stats.mean_mm == Approx(0.5));
  CHECK(p.stats.max_mm == Approx(0.5));
  for (int r = 0; r < 20; ++r) CHECK(p.reference_of_query[r] == r);
  for (int r = 20; r < 30; ++r) CHECK(p.reference_of_query[r] == -1);

  // A perfect superposition associates every query point at distance 0.
  const StructurePairing same = closest_point_unique_pairing(reference, reference);
  CHECK(same.percent_associated == 100.0);
  CHECK(same.stats.max_mm == 0.0);

  // Exact ties (two query points at the same distance) keep the lower row.
  Positions twins(2, 3);
  twins << 0, 1, 0, 0, -1, 0;
  const StructurePairing tie = closest_point_unique_pairing(twins, reference);
  CHECK(tie.reference_of_query[0] == 0);
  CHECK(tie.reference_of_query[1] == -1);
  CHECK(tie.percent_associated == 50.0);

  CHECK_THROWS_WITH(closest_point_unique_pairing(Positions(0, 3), reference), Catch::Contains("0 query"));
}

TEST_CASE("the dense field score compares a field with the true field over the brain voxels", "[landmarks][dense]") {
  // 4 x 3 x 2 voxels of 1 mm at the origin; brain (label 1) and tumor (2) on x < 2, none elsewhere.
  const std::array<double, 16> X{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  LabelVolume labels = make_volume<std::uint16_t>({4, 3, 2}, X, 0);
  VectorVolume truth = make_volume<std::array<float, 3>>({4, 3, 2}, X, {0.f, 0.f, 0.f});
  for (std::int64_t k = 0; k < 2; ++k)
    for (std::int64_t j = 0; j < 3; ++j)
      for (std::int64_t i = 0; i < 2; ++i) {
        labels.at(i, j, k) = i == 0 ? 1 : 2;
        truth.at(i, j, k) = {3.f, 0.f, 4.f};  // 5 mm
      }
  truth.at(3, 0, 0) = {100.f, 0.f, 0.f};  // outside the brain labels: never counted
  const std::vector<int> brain{1, 2};

  const DenseFieldScore same = score_dense_field(truth, labels, brain, truth);
  CHECK(same.voxels == 12);
  CHECK(same.outside_field == 0);
  CHECK(same.before_mean_mm == Approx(5));
  CHECK(same.after_mean_mm == Approx(0).margin(1e-6));

  const VectorVolume zero = make_volume<std::array<float, 3>>({4, 3, 2}, X, {0.f, 0.f, 0.f});
  const DenseFieldScore none = score_dense_field(truth, labels, brain, zero);
  CHECK(none.after_mean_mm == Approx(5));
  CHECK(none.after_p95_mm == Approx(5));
  CHECK(none.after_max_mm == Approx(5));

  // Only the tumor label: half the voxels.
  CHECK(score_dense_field(truth, labels, {2}, truth).voxels == 6);

  // A field on a grid that covers only x = 1..3: the x = 0 voxels count with u = 0.
  const std::array<double, 16> shifted{1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  VectorVolume partial = make_volume<std::array<float, 3>>({3, 3, 2}, shifted, {3.f, 0.f, 4.f});
  const DenseFieldScore part = score_dense_field(truth, labels, brain, partial);
  CHECK(part.outside_field == 6);
  CHECK(part.after_mean_mm == Approx(2.5));  // half the voxels at 0 mm, half at 5 mm
  CHECK(part.after_max_mm == Approx(5));

  CHECK_THROWS_WITH(score_dense_field(truth, make_volume<std::uint16_t>({4, 3, 1}, X, 1), brain, truth),
                    Catch::Contains("grids of different sizes"));
  CHECK_THROWS_WITH(score_dense_field(truth, labels, {7}, truth), Catch::Contains("no voxel carries a brain label"));
}

TEST_CASE("skeleton recall and precision against a true tree, by length", "[landmarks][skeleton]") {
  // True tree: two 10 mm vessels along x, at y = 0 and y = 20.
  SkeletonGraph truth;
  truth.points_ras_mm = {{0, 0, 0}, {10, 0, 0}, {0, 20, 0}, {10, 20, 0}};
  truth.edges = {{0, 1}, {2, 3}};
  const auto everywhere = [](const Eigen::Vector3d&) { return true; };
  // Extracted: the first half of vessel 1, 1 mm off its axis, and a 5 mm spurious vessel
  // far from both.
  SkeletonGraph extracted;
  extracted.points_ras_mm = {{0, 1, 0}, {5, 1, 0}, {0, 10, 0}, {5, 10, 0}};
  extracted.edges = {{0, 1}, {2, 3}};
  const SkeletonMatch m = match_skeleton(truth, extracted, everywhere, 1.5);
  CHECK(m.true_length_mm == Approx(20));
  CHECK(m.extracted_length_mm == Approx(10));
  // Within 1.5 mm of the extracted half, 1 mm off axis: x in [0, 5 + sqrt(1.5^2 - 1)], 6.1
  // of 20 mm; on the 0.5 mm samples, 13 of 40.
  CHECK(m.recall == Approx(13.0 / 40).margin(1e-9));
  CHECK(m.precision == Approx(0.5).margin(0.03));  // 5 of 10 mm
  // Counting only y < 15: the second true vessel and the spurious one (y = 10, inside) count.
  const auto near_origin = [](const Eigen::Vector3d& p) { return p.y() < 15; };
  const SkeletonMatch first = match_skeleton(truth, extracted, near_origin, 1.5);
  CHECK(first.true_length_mm == Approx(10));
  CHECK(first.recall == Approx(13.0 / 20).margin(1e-9));
  // An empty extraction recovers nothing; the tree against itself everything.
  CHECK(match_skeleton(truth, SkeletonGraph{}, everywhere, 1.5).recall == 0);
  const SkeletonMatch self = match_skeleton(truth, truth, everywhere, 1.5);
  CHECK(self.recall == Approx(1));
  CHECK(self.precision == Approx(1));
}

TEST_CASE("the tree-in-view score counts the true tree's nodes inside the US sweep only", "[landmarks][skeleton]") {
  // Four nodes along x at 0, 4, 8, 12 mm, each moved by (0, 0, -2) mm (+ x / 4 mm for the
  // last two); a US volume of 1 mm voxels over x = 0..9 whose swept region (> 0) is x <= 5.
  const auto dir = std::filesystem::temp_directory_path() / ("tree_in_view_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string tree = (dir / "tree.json").string();
  std::ofstream(tree) << R"({"frame": "RAS", "units": "mm",
    "points_before": [[0, 0, 0], [4, 0, 0], [8, 0, 0], [12, 0, 0]],
    "points_after":  [[0, 0, -2], [4, 0, -2], [8, 0, -4], [12, 0, -5]],
    "edges": [[0, 1], [1, 2], [2, 3]]})";
  CaseTruth truth;
  read_vessel_tree_json(tree, &truth);
  REQUIRE(truth.vessel_tree_before_mm.rows() == 4);
  const std::array<double, 16> X{1, 0, 0, 0, 0, 1, 0, -2, 0, 0, 1, -6, 0, 0, 0, 1};
  ScalarVolume us = make_volume<float>({10, 5, 9}, X, 0.f);
  for (std::int64_t k = 0; k < 9; ++k)
    for (std::int64_t j = 0; j < 5; ++j)
      for (std::int64_t i = 0; i <= 5; ++i) us.at(i, j, k) = 1.f;
  CHECK(points_inside_volume(truth.vessel_tree_after, us) == std::vector<int>{0, 1});
  // Where a Doppler shows them: the nodes whose nearest voxel reaches its threshold.
  ScalarVolume doppler = us;
  doppler.at(4, 2, 4) = 5.f;  // the node at 4 mm (after: z = -2, voxel k = 4)
  CHECK(points_inside_volume(truth.vessel_tree_after, doppler, [](float v) { return v >= 5.f; }) ==
        std::vector<int>{1});
  const SkeletonGraph shown = tree_inside_volume(truth.vessel_tree_after, doppler, [](float v) { return v >= 5.f; });
  CHECK(shown.points_ras_mm.size() == 1);
  CHECK(shown.edges.empty());  // its neighbours are not shown
  const std::array<double, 16> F{1, 0, 0, -2, 0, 1, 0, -2, 0, 0, 1, -2, 0, 0, 0, 1};
  const VectorVolume exact = make_volume<std::array<float, 3>>({20, 5, 5}, F, {0.f, 0.f, -2.f});
  const auto hit = score_tree_in_view(truth, us, exact);
  REQUIRE(hit);
  CHECK(hit->before.count == 2);  // the nodes at 8 and 12 mm lie outside the sweep, however wrong u is there
  CHECK(hit->before.mean_mm == Approx(2));
  CHECK(hit->after.mean_mm == Approx(0).margin(1e-6));
  CHECK(hit->percent_shift_corrected == Approx(100));
  const VectorVolume half = make_volume<std::array<float, 3>>({20, 5, 5}, F, {0.f, 0.f, -1.f});
  CHECK(score_tree_in_view(truth, us, half)->percent_shift_corrected == Approx(50));

  // No points_before: no score. No node in the sweep: no score.
  CaseTruth after_only = truth;
  after_only.vessel_tree_before_mm = Positions(0, 3);
  CHECK_FALSE(score_tree_in_view(after_only, us, exact));
  CHECK_FALSE(score_tree_in_view(truth, make_volume<float>({10, 5, 9}, X, 0.f), exact));

  // points_before that do not pair with points_after by row are refused, naming both counts.
  std::ofstream(tree) << R"({"points_before": [[0, 0, 0]], "points_after": [[0, 0, -2], [4, 0, -2]], "edges": []})";
  CHECK_THROWS_WITH(read_vessel_tree_json(tree, &truth), Catch::Contains("points_before has 1 points for 2 points_after"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("write_vessel_tree_json writes a tree that read_vessel_tree_json reads back, radii included", "[landmarks][skeleton]") {
  const auto dir = std::filesystem::temp_directory_path() / ("tree_json_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "tree.json").string();
  SkeletonGraph tree;
  tree.points_ras_mm = {{0.25, -1, 2}, {3, 4.5, -6}, {7, 8, 9.125}};
  tree.edges = {{0, 1}, {1, 2}};
  tree.radii_mm = {0.5, 0.75, 1};
  write_vessel_tree_json(tree, path);
  CaseTruth back;
  read_vessel_tree_json(path, &back);
  CHECK(back.vessel_tree_after.points_ras_mm == tree.points_ras_mm);
  CHECK(back.vessel_tree_after.edges == tree.edges);
  CHECK(back.vessel_tree_after.radii_mm == tree.radii_mm);
  CHECK(back.vessel_tree_before_mm.rows() == 0);  // what a US extraction gives: intraop positions only

  tree.radii_mm.clear();  // unknown radii are left out, not written as zeros
  write_vessel_tree_json(tree, path);
  read_vessel_tree_json(path, &back);
  CHECK(back.vessel_tree_after.radii_mm.empty());
  CHECK_THROWS_WITH(write_vessel_tree_json(tree, (dir / "no" / "such" / "folder.json").string()),
                    Catch::Contains("cannot write") && Catch::Contains("folder.json"));
  std::filesystem::remove_all(dir);
}
