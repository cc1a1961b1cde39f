#include "preop/phantom/colin27_anatomy.h"

#include "preop/phantom/label_numbers.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace brainshift {

Anatomy make_colin27_anatomy(const ScalarVolume& t1, const LabelVolume& aal) {
  namespace L = phantom_labels;
  if (t1.size != aal.size) throw std::invalid_argument("colin27: T1 and AAL volumes differ in size");
  for (int e = 0; e < 16; ++e) {
    if (std::abs(t1.X_ras_ijk[e] - aal.X_ras_ijk[e]) > 1e-3) {
      throw std::invalid_argument("colin27: T1 and AAL volumes differ in geometry (X_ras_ijk element " +
                                  std::to_string(e) + ")");
    }
  }
  Anatomy anatomy;
  anatomy.name = "colin27";
  anatomy.t1 = t1;
  anatomy.labels = make_volume<std::uint16_t>(t1.size, t1.X_ras_ijk, L::kBackground);
  auto& labels = anatomy.labels;
  const auto size = t1.size;
  const double h_x = std::abs(t1.X_ras_ijk[0]);
  std::vector<float> brain_values;
  for (std::int64_t k = 0; k < size[2]; ++k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const float v = t1.at(i, j, k);
        if (!(v > 0)) continue;
        brain_values.push_back(v);
        const auto p = t1.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const std::uint16_t a = aal.at(i, j, k);
        std::uint16_t label = L::kBrain;
        if (a >= 91 && a <= 116) {
          label = L::kCerebellum;
        } else if (std::abs(p[0]) <= 16 && p[1] >= -45 && p[1] <= -5 && p[2] <= -8) {
          label = L::kBrainstem;
        }
        labels.at(i, j, k) = label;
      }
    }
  }
  if (brain_values.empty()) throw std::invalid_argument("colin27: the T1 volume has no voxel above 0");
  std::nth_element(brain_values.begin(), brain_values.begin() + brain_values.size() / 2, brain_values.end());
  anatomy.csf_t1_threshold = 0.5f * brain_values[brain_values.size() / 2];

  // Tentorium: per (i, j) column, the voxels just above the top of the cerebellum.
  std::vector<std::int64_t> tentorium_k(static_cast<std::size_t>(size[0] * size[1]), -1);
  for (std::int64_t j = 0; j < size[1]; ++j) {
    for (std::int64_t i = 0; i < size[0]; ++i) {
      std::int64_t top = -1;
      for (std::int64_t k = size[2] - 1; k >= 0; --k) {
        if (labels.at(i, j, k) == L::kCerebellum) {
          top = k;
          break;
        }
      }
      if (top < 0) continue;
      bool cerebrum_above = false;
      for (std::int64_t k = top + 1; k <= std::min(top + 4, size[2] - 1); ++k) cerebrum_above |= labels.at(i, j, k) == L::kBrain;
      if (!cerebrum_above) continue;
      for (std::int64_t k = top + 1; k <= std::min(top + 2, size[2] - 1); ++k) {
        const std::uint16_t l = labels.at(i, j, k);
        if (l == L::kBrain || l == L::kBackground) labels.at(i, j, k) = L::kTentorium;
      }
      tentorium_k[static_cast<std::size_t>(i + size[0] * j)] = top + 1;
    }
  }

  // Falx: per (j, k) row, the darkest voxel near x = 0, if the fissure is open there.
  const auto mid = index_of_ras(t1.X_ras_ijk, {0.0, 0.0, 0.0});
  const std::int64_t i_mid = static_cast<std::int64_t>(std::lround(mid[0]));
  const std::int64_t reach = static_cast<std::int64_t>(std::lround(3.0 / h_x));
  for (std::int64_t k = 0; k < size[2]; ++k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      std::int64_t best = -1;
      float best_value = anatomy.csf_t1_threshold;
      bool cerebrum_left = false, cerebrum_right = false;
      for (std::int64_t i = std::max<std::int64_t>(0, i_mid - 3 * reach); i <= std::min(size[0] - 1, i_mid + 3 * reach); ++i) {
        if (labels.at(i, j, k) != L::kBrain) continue;
        (i < i_mid ? cerebrum_left : cerebrum_right) = true;
      }
      if (!cerebrum_left || !cerebrum_right) continue;
      for (std::int64_t i = std::max<std::int64_t>(0, i_mid - reach); i <= std::min(size[0] - 1, i_mid + reach); ++i) {
        const std::uint16_t l = labels.at(i, j, k);
        if (l != L::kBrain && l != L::kBackground) continue;
        const std::int64_t t = tentorium_k[static_cast<std::size_t>(i + size[0] * j)];
        if (t >= 0 && k <= t) continue;  // below the tentorium: no falx cerebri
        const float v = l == L::kBackground ? 0.0f : t1.at(i, j, k);
        if (v < best_value || (v == best_value && best >= 0 && std::abs(i - i_mid) < std::abs(best - i_mid))) {
          best = i;
          best_value = v;
        }
      }
      if (best >= 0) labels.at(best, j, k) = L::kFalx;
    }
  }

  double c[3] = {0, 0, 0};
  std::int64_t n = 0;
  for (std::int64_t k = 0; k < size[2]; ++k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      for (std::int64_t i = 0; i < size[0]; ++i) {
        if (labels.at(i, j, k) != L::kBrain) continue;
        const auto p = t1.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        c[0] += p[0], c[1] += p[1], c[2] += p[2];
        ++n;
      }
    }
  }
  for (int a = 0; a < 3; ++a) anatomy.centre_ras_mm[a] = c[a] / static_cast<double>(n);
  anatomy.midline_x_mm = 0;
  return anatomy;
}

}  // namespace brainshift
