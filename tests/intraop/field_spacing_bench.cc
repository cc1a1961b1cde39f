// Benchmark: how coarse the forward displacement field may be (issue 15, item 5).
//
// For each case (a model bundle and its US acquisition), registers with the biomechanical
// method and the parameters of config/brainshift.yaml (the returned state, converged or
// not: the status is printed; the question here is how the field of a deformed FE mesh
// resamples), computes u on the MRI grid, then on grids of 1-4 mm over the same box
// (voxel_grid.h, resampled_grid), and prints, over the MRI voxels inside the rest mesh,
// |u_coarse(x) - u(x)| with u_coarse sampled trilinearly at x, without and with u extended
// by 2 voxels beyond the mesh (extend_outside): median, 99th percentile and
// maximum in mm, with the size of the field as one IMAGE (3 x float32 per voxel) and the
// time to compute it. No pass/fail.
//
//   field_spacing_bench CONFIG BUNDLE DOPPLER BMODE [BUNDLE DOPPLER BMODE ...]
#include "imaging/image_io.h"
#include "intraop/image_update.h"
#include "intraop/intraop_registration.h"
#include "intraop/us_extraction.h"
#include "intraop/voxel_grid.h"
#include "preop/model_bundle.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

using namespace brainshift;

namespace {

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  const auto k = static_cast<std::size_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

void run_case(const Parameters& parameters, int extend_layers, const std::string& bundle_path, const std::string& doppler_path,
              const std::string& bmode_path) {
  const ModelBundle bundle = load_model_bundle(bundle_path);
  const RegistrationEngine engine(bundle.model, bundle.compliance);
  const UsExtraction extraction =
      extract_us_data(read_scalar_volume(doppler_path), read_scalar_volume(bmode_path), parameters);
  const IntraopResult result =
      register_intraop(engine, extraction.data, parameters, RegistrationMethod::kBiomechanical);
  const VoxelGrid mri(bundle.mri);
  const ForwardDisplacementField reference = forward_displacement_field(bundle.model.mesh, result.node_positions_mm, mri);
  double largest_mm = 0;
  for (std::int64_t v = 0; v < mri.voxel_count(); ++v) {
    const auto& u = reference.displacement_mm.voxels[static_cast<std::size_t>(v)];
    largest_mm = std::max(largest_mm, std::sqrt(double(u[0]) * u[0] + double(u[1]) * u[1] + double(u[2]) * u[2]));
  }
  std::printf("%s: solve %s in %d steps, largest |u| %.2f mm, %lld voxels inside the mesh\n", bundle_path.c_str(),
              to_string(result.solve.status).c_str(), result.solve.steps, largest_mm,
              static_cast<long long>(reference.inside_count));
  std::printf("  field extended by %d voxels outside the mesh (image_update.h, extend_outside)\n", extend_layers);
  std::printf("  spacing_mm  grid          MB     compute_s  err_p50_mm  err_p99_mm  err_max_mm\n");
  for (double spacing : {1.0, 1.5, 2.0, 2.5, 3.0, 4.0}) {
    const VoxelGrid coarse = resampled_grid(mri, spacing);
    const auto t0 = std::chrono::steady_clock::now();
    ForwardDisplacementField field = forward_displacement_field(bundle.model.mesh, result.node_positions_mm, coarse);
    if (extend_layers > 0) extend_outside(field, extend_layers);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::vector<double> errors;
    errors.reserve(static_cast<std::size_t>(reference.inside_count));
    for (std::int64_t k = 0; k < mri.size()[2]; ++k) {
      for (std::int64_t j = 0; j < mri.size()[1]; ++j) {
        for (std::int64_t i = 0; i < mri.size()[0]; ++i) {
          const std::int64_t v = i + mri.size()[0] * (j + mri.size()[1] * k);
          if (!reference.inside.voxels[static_cast<std::size_t>(v)]) continue;
          const Eigen::Vector3d p = mri.ras_of_index(Eigen::Vector3d(double(i), double(j), double(k)));
          const auto u = sample_trilinear(field.displacement_mm, coarse, p);
          const auto& r = reference.displacement_mm.voxels[static_cast<std::size_t>(v)];
          if (!u) continue;
          errors.push_back((*u - Eigen::Vector3d(r[0], r[1], r[2])).norm());
        }
      }
    }
    std::printf("  %10.1f  %4lldx%4lldx%4lld  %6.1f  %9.3f  %10.4f  %10.4f  %10.4f\n", spacing,
                static_cast<long long>(coarse.size()[0]), static_cast<long long>(coarse.size()[1]),
                static_cast<long long>(coarse.size()[2]), 12.0 * double(coarse.voxel_count()) / 1e6, seconds,
                percentile(errors, 0.5), percentile(errors, 0.99), errors.empty() ? 0 : *std::max_element(errors.begin(), errors.end()));
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5 || (argc - 2) % 3 != 0) {
    std::fprintf(stderr, "usage: field_spacing_bench CONFIG BUNDLE DOPPLER BMODE [BUNDLE DOPPLER BMODE ...]\n");
    return 2;
  }
  const Parameters parameters = load_parameters_yaml(argv[1]);
  for (int a = 2; a + 2 < argc; a += 3) {
    for (int layers : {0, 2}) run_case(parameters, layers, argv[a], argv[a + 1], argv[a + 2]);
  }
  return 0;
}
