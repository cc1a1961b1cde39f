#include "preop/phantom/anatomy.h"
#include "preop/phantom/ellipsoid_anatomy.h"
#include "preop/phantom/label_numbers.h"
#include "test_anatomy.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <map>

namespace brainshift {
namespace L = phantom_labels;

TEST_CASE("ellipsoid anatomy has every label of the phantom", "[anatomy]") {
  const Anatomy& a = test::ellipsoid_anatomy();
  std::map<std::uint16_t, long> count;
  for (auto l : a.labels.voxels) ++count[l];
  for (auto l : {L::kBrain, L::kFalx, L::kTentorium, L::kCerebellum, L::kBrainstem}) {
    CAPTURE(l);
    CHECK(count[l] > 50);
  }
  CHECK(count[L::kTumor] == 0);  // the tumor comes later
  CHECK(a.t1.size == a.labels.size);
}

TEST_CASE("ellipsoid falx lies on the midline and splits the cerebrum", "[anatomy]") {
  const Anatomy& a = test::ellipsoid_anatomy();
  long falx = 0;
  for (std::int64_t k = 0; k < a.labels.size[2]; ++k) {
    for (std::int64_t j = 0; j < a.labels.size[1]; ++j) {
      for (std::int64_t i = 0; i < a.labels.size[0]; ++i) {
        if (a.labels.at(i, j, k) != L::kFalx) continue;
        ++falx;
        const auto p = a.labels.ras_of_index(double(i), double(j), double(k));
        REQUIRE(std::abs(p[0] - a.midline_x_mm) <= 0.5 * std::abs(a.labels.X_ras_ijk[0]) + 1e-9);
      }
    }
  }
  REQUIRE(falx > 0);
  // Straight above the centre, the midline is falx from the callosum to the top.
  CHECK(label_at(a.labels, {0, 0, 50}) == L::kFalx);
  CHECK(label_at(a.labels, {20, 0, 50}) == L::kBrain);
}

TEST_CASE("ellipsoid tentorium lies just above the cerebellum", "[anatomy]") {
  // Every tentorium voxel has a cerebellum voxel within 3 voxels that is lower than it.
  const Anatomy& a = test::ellipsoid_anatomy();
  const auto& v = a.labels;
  long checked = 0;
  for (std::int64_t k = 3; k + 3 < v.size[2]; ++k) {
    for (std::int64_t j = 3; j + 3 < v.size[1]; ++j) {
      for (std::int64_t i = 3; i + 3 < v.size[0]; ++i) {
        if (v.at(i, j, k) != L::kTentorium) continue;
        bool cerebellum_below = false;
        for (std::int64_t dk = -3; dk < 0; ++dk) {
          for (std::int64_t dj = -3; dj <= 3; ++dj) {
            for (std::int64_t di = -3; di <= 3; ++di) cerebellum_below |= v.at(i + di, j + dj, k + dk) == L::kCerebellum;
          }
        }
        CAPTURE(i, j, k);
        REQUIRE(cerebellum_below);
        ++checked;
      }
    }
  }
  CHECK(checked > 50);
}

TEST_CASE("index_of_ras inverts ras_of_index on an oblique grid", "[anatomy]") {
  ScalarVolume v;
  v.X_ras_ijk = {0.3, -0.4, 0.0, 10, 0.4, 0.3, 0.0, -5, 0.0, 0.0, 0.5, 2, 0, 0, 0, 1};
  const auto p = v.ras_of_index(3.5, -2.0, 7.25);
  const auto ijk = index_of_ras(v.X_ras_ijk, p);
  CHECK(ijk[0] == Approx(3.5));
  CHECK(ijk[1] == Approx(-2.0));
  CHECK(ijk[2] == Approx(7.25));
}

TEST_CASE("bad ellipsoid options are refused by name", "[anatomy]") {
  EllipsoidAnatomyOptions o;
  o.voxel_mm = 0;
  CHECK_THROWS_WITH(make_ellipsoid_anatomy(o, 1), Catch::Contains("voxel size"));
}

}  // namespace brainshift
