#include "preop/phantom/tumor.h"

#include "preop/phantom/label_numbers.h"
#include "preop/phantom/seeding.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

namespace brainshift {
namespace {

std::array<double, 3> normalized(std::array<double, 3> v) {
  const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  for (double& c : v) c /= n;
  return v;
}

}  // namespace

Hemisphere parse_hemisphere(const std::string& text) {
  if (text == "right") return Hemisphere::kRight;
  if (text == "left") return Hemisphere::kLeft;
  throw std::invalid_argument("unknown hemisphere '" + text + "' (known: right, left)");
}

std::string to_string(Hemisphere hemisphere) { return hemisphere == Hemisphere::kRight ? "right" : "left"; }

TumorSite parse_tumor_site(const std::string& text) {
  if (text == "frontal") return TumorSite::kFrontal;
  if (text == "temporal") return TumorSite::kTemporal;
  if (text == "parietal") return TumorSite::kParietal;
  throw std::invalid_argument("unknown tumor site '" + text + "' (known: frontal, temporal, parietal)");
}

std::string to_string(TumorSite site) {
  switch (site) {
    case TumorSite::kFrontal: return "frontal";
    case TumorSite::kTemporal: return "temporal";
    case TumorSite::kParietal: return "parietal";
  }
  return "?";
}

std::array<double, 3> site_direction(TumorSite site) {
  switch (site) {
    case TumorSite::kFrontal: return normalized({0.50, 0.75, 0.40});
    case TumorSite::kTemporal: return normalized({0.90, -0.10, -0.35});
    case TumorSite::kParietal: return normalized({0.50, -0.55, 0.65});
  }
  return {1, 0, 0};
}

double Tumor::radius_mm(const std::array<double, 3>& d) const {
  double f = 1;
  for (std::size_t k = 0; k < shape_directions.size(); ++k) {
    const auto& v = shape_directions[k];
    f += shape_amplitudes[k] * (d[0] * v[0] + d[1] * v[1] + d[2] * v[2]);
  }
  return mean_radius_mm * f;
}

bool Tumor::contains(const std::array<double, 3>& p) const {
  const std::array<double, 3> r{p[0] - centre_ras_mm[0], p[1] - centre_ras_mm[1], p[2] - centre_ras_mm[2]};
  const double n = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  if (n == 0) return true;
  return n <= radius_mm({r[0] / n, r[1] / n, r[2] / n});
}

Tumor insert_tumor(Anatomy& anatomy, TumorSite site, const TumorOptions& options, std::uint64_t seed) {
  if (!(options.mean_radius_mm > 0) || !(options.irregularity >= 0 && options.irregularity < 0.5) ||
      !(options.cortex_gap_mm >= 0) || !(options.jitter_mm >= 0)) {
    throw std::invalid_argument("tumor options: radius " + std::to_string(options.mean_radius_mm) +
                                " mm, irregularity " + std::to_string(options.irregularity) + ", gap " +
                                std::to_string(options.cortex_gap_mm) + " mm, jitter " +
                                std::to_string(options.jitter_mm) + " mm out of range");
  }
  namespace L = phantom_labels;
  std::mt19937_64 rng(derive_seed(seed, "tumor"));
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);

  // March from the cerebrum centre along the site direction to the last tissue voxel.
  auto d = site_direction(site);
  if (options.hemisphere == Hemisphere::kLeft) d[0] = -d[0];
  const auto& c = anatomy.centre_ras_mm;
  double last_inside = -1;
  for (double t = 0; t < 200; t += 0.5) {
    const std::uint16_t l = label_at(anatomy.labels, {c[0] + t * d[0], c[1] + t * d[1], c[2] + t * d[2]});
    if (l == L::kBrain) last_inside = t;
  }
  if (last_inside <= 0) throw std::invalid_argument("tumor site " + to_string(site) + ": the ray never leaves the brain");

  Tumor tumor;
  tumor.mean_radius_mm = options.mean_radius_mm;
  tumor.cortex_point_ras_mm = {c[0] + last_inside * d[0], c[1] + last_inside * d[1], c[2] + last_inside * d[2]};
  const double depth = options.mean_radius_mm + options.cortex_gap_mm;
  for (int a = 0; a < 3; ++a) {
    tumor.centre_ras_mm[a] = tumor.cortex_point_ras_mm[a] - depth * d[a] + options.jitter_mm * uniform(rng);
  }
  constexpr int kShapeTerms = 6;
  for (int k = 0; k < kShapeTerms; ++k) {
    tumor.shape_directions.push_back(normalized({gauss(rng), gauss(rng), gauss(rng)}));
    tumor.shape_amplitudes.push_back(options.irregularity / kShapeTerms * uniform(rng));
  }

  // Heterogeneity: a few smooth random waves of +-10% of the tumor value.
  struct Wave {
    std::array<double, 3> k;
    double phase;
  };
  std::vector<Wave> waves;
  for (int w = 0; w < 4; ++w) {
    const auto dir = normalized({gauss(rng), gauss(rng), gauss(rng)});
    const double wavenumber = 2 * M_PI / (4 + 4 * (uniform(rng) + 1));  // wavelengths 4-12 mm
    waves.push_back({{dir[0] * wavenumber, dir[1] * wavenumber, dir[2] * wavenumber}, M_PI * uniform(rng)});
  }
  auto& labels = anatomy.labels;
  auto& t1 = anatomy.t1;
  const double reach = options.mean_radius_mm * (1 + options.irregularity) + 2;
  const auto lo = index_of_ras(labels.X_ras_ijk, {tumor.centre_ras_mm[0] - reach, tumor.centre_ras_mm[1] - reach,
                                                  tumor.centre_ras_mm[2] - reach});
  const auto hi = index_of_ras(labels.X_ras_ijk, {tumor.centre_ras_mm[0] + reach, tumor.centre_ras_mm[1] + reach,
                                                  tumor.centre_ras_mm[2] + reach});
  std::array<std::int64_t, 3> from, to;
  for (int a = 0; a < 3; ++a) {
    from[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(std::min(lo[a], hi[a]))), 0, labels.size[a] - 1);
    to[a] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil(std::max(lo[a], hi[a]))), 0, labels.size[a] - 1);
  }
  for (std::int64_t k = from[2]; k <= to[2]; ++k) {
    for (std::int64_t j = from[1]; j <= to[1]; ++j) {
      for (std::int64_t i = from[0]; i <= to[0]; ++i) {
        if (labels.at(i, j, k) != L::kBrain) continue;
        const auto p = labels.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const std::array<double, 3> r{p[0] - tumor.centre_ras_mm[0], p[1] - tumor.centre_ras_mm[1],
                                      p[2] - tumor.centre_ras_mm[2]};
        const double n = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        const double surface = n > 0 ? tumor.radius_mm({r[0] / n, r[1] / n, r[2] / n}) : tumor.mean_radius_mm;
        const double inside = std::clamp(surface - n + 0.5, 0.0, 1.0);  // 1 mm blend at the border
        if (inside <= 0) continue;
        if (n <= surface) labels.at(i, j, k) = L::kTumor;
        double value = options.t1_value;
        for (const auto& w : waves) value *= 1 + 0.025 * std::sin(w.k[0] * p[0] + w.k[1] * p[1] + w.k[2] * p[2] + w.phase);
        value += 2.0 * gauss(rng);
        float& v = t1.at(i, j, k);
        v = static_cast<float>((1 - inside) * v + inside * value);
      }
    }
  }
  return tumor;
}

}  // namespace brainshift
