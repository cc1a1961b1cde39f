// Labels of the Colin27 phantom where they belong, on Debian's mricron-data templates
// (installed by scripts/setup.sh).
#include "imaging/image_io.h"
#include "preop/phantom/colin27_anatomy.h"
#include "preop/phantom/label_numbers.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <map>

namespace brainshift {
namespace {
namespace L = phantom_labels;

const Anatomy& colin27() {
  static const Anatomy a = make_colin27_anatomy(read_scalar_volume(kColin27T1Path), read_label_volume(kColin27AalPath));
  return a;
}

}  // namespace

TEST_CASE("Colin27 labels: every structure present, falx on the midline", "[colin27]") {
  const Anatomy& a = colin27();
  std::map<std::uint16_t, long> count;
  for (auto l : a.labels.voxels) ++count[l];
  for (auto l : {L::kBrain, L::kFalx, L::kTentorium, L::kCerebellum, L::kBrainstem}) {
    CAPTURE(l);
    CHECK(count[l] > 100);
  }
  long falx = 0;
  for (std::int64_t k = 0; k < a.labels.size[2]; ++k) {
    for (std::int64_t j = 0; j < a.labels.size[1]; ++j) {
      for (std::int64_t i = 0; i < a.labels.size[0]; ++i) {
        if (a.labels.at(i, j, k) != L::kFalx) continue;
        ++falx;
        const auto p = a.labels.ras_of_index(double(i), double(j), double(k));
        REQUIRE(std::abs(p[0] - a.midline_x_mm) <= 3.0 + 1e-9);
      }
    }
  }
  CHECK(falx > 1000);
}

TEST_CASE("Colin27 tentorium lies above the cerebellum, brainstem at the midline", "[colin27]") {
  const Anatomy& a = colin27();
  const auto& v = a.labels;
  long tentorium = 0;
  for (std::int64_t k = 3; k + 3 < v.size[2]; ++k) {
    for (std::int64_t j = 0; j < v.size[1]; ++j) {
      for (std::int64_t i = 0; i < v.size[0]; ++i) {
        const auto l = v.at(i, j, k);
        if (l == L::kTentorium) {
          bool cerebellum_below = false;
          for (std::int64_t dk = -3; dk < 0; ++dk) cerebellum_below |= v.at(i, j, k + dk) == L::kCerebellum;
          CAPTURE(i, j, k);
          REQUIRE(cerebellum_below);
          ++tentorium;
        } else if (l == L::kBrainstem) {
          const auto p = v.ras_of_index(double(i), double(j), double(k));
          REQUIRE(std::abs(p[0] - a.midline_x_mm) <= 16.0 + 1e-9);
        }
      }
    }
  }
  CHECK(tentorium > 500);
}

}  // namespace brainshift
