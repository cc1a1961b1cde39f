#include "intraop/elastix_reference.h"

#include "imaging/image_io.h"
#include "intraop/parallel_for.h"

#include <Eigen/Core>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace brainshift {
namespace {

namespace fs = std::filesystem;

constexpr int kLogTailLines = 25;

// The temporary folder of one call, unique (mkdtemp), removed on scope exit unless kept.
class WorkFolder {
 public:
  WorkFolder(const std::string& parent, bool keep) : keep_(keep) {
    const fs::path base = parent.empty() ? fs::temp_directory_path() : fs::path(parent);
    std::string pattern = (base / "brainshift_elastix_XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw std::runtime_error("cannot create a temporary folder in " + base.string() + ": " + std::strerror(errno));
    }
    path_ = pattern;
  }
  ~WorkFolder() {
    if (keep_) return;
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  WorkFolder(const WorkFolder&) = delete;
  WorkFolder& operator=(const WorkFolder&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  bool keep_;
};

// The last `lines` lines of a text file ("" when it cannot be read).
std::string file_tail(const fs::path& path, int lines) {
  std::ifstream in(path, std::ios::binary);
  std::vector<std::string> kept;
  for (std::string line; std::getline(in, line);) {
    kept.push_back(std::move(line));
    if (static_cast<int>(kept.size()) > lines) kept.erase(kept.begin());
  }
  std::string tail;
  for (const std::string& line : kept) tail += line + '\n';
  return tail;
}

// Runs argv[0] (PATH lookup unless it holds a '/') with stdout and stderr into
// `console_log` and stdin from /dev/null; returns the wait status.
int run_program(const std::vector<std::string>& argv, const fs::path& console_log) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, console_log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int r = ::posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (r != 0) throw std::runtime_error("cannot start '" + argv[0] + "': " + std::strerror(r));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw std::runtime_error("waitpid on '" + argv[0] + "': " + std::strerror(errno));
  }
  return status;
}

// Runs a program; on failure throws naming it, its exit status, the folder and the tail
// of `log` (the program's own log, else its console output).
void run_or_throw(const std::vector<std::string>& argv, const fs::path& folder, const fs::path& log,
                  const std::string& console_name) {
  const fs::path console = folder / console_name;
  const int status = run_program(argv, console);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  const std::string how = WIFEXITED(status) ? "exit status " + std::to_string(WEXITSTATUS(status))
                          : WIFSIGNALED(status) ? "signal " + std::to_string(WTERMSIG(status))
                                                : "wait status " + std::to_string(status);
  std::string tail = file_tail(log, kLogTailLines);
  if (tail.empty()) tail = file_tail(console, kLogTailLines);
  throw std::runtime_error("'" + argv[0] + "' failed (" + how + ") in " + folder.string() + "; end of its log:\n" + tail);
}

void check_options(const ElastixOptions& o) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("elastix reference: " + what); };
  if (!(o.grid_spacing_mm > 0) || !std::isfinite(o.grid_spacing_mm))
    bad("grid_spacing_mm " + std::to_string(o.grid_spacing_mm) + " is not a positive finite value");
  if (o.iterations < 1) bad("iterations " + std::to_string(o.iterations) + " < 1");
  if (o.samples < 1) bad("samples " + std::to_string(o.samples) + " < 1");
  if (o.resolutions < 1 || o.resolutions > 8) bad("resolutions " + std::to_string(o.resolutions) + " not in [1, 8]");
  if (o.histogram_bins < 4) bad("histogram_bins " + std::to_string(o.histogram_bins) + " < 4");
  if (o.thread_count < 0) bad("thread_count " + std::to_string(o.thread_count) + " < 0");
  if (!(o.inversion_tolerance_mm > 0) || !std::isfinite(o.inversion_tolerance_mm))
    bad("inversion_tolerance_mm " + std::to_string(o.inversion_tolerance_mm) + " is not a positive finite value");
  if (o.inversion_max_iterations < 1)
    bad("inversion_max_iterations " + std::to_string(o.inversion_max_iterations) + " < 1");
  if (o.elastix_program.empty()) bad("elastix_program is empty");
  if (o.transformix_program.empty()) bad("transformix_program is empty");
}

// Settings shared by both stages (elastix parameter-file syntax).
std::string common_parameters(const ElastixOptions& o) {
  std::ostringstream p;
  p << "(FixedInternalImagePixelType \"float\")\n"
       "(MovingInternalImagePixelType \"float\")\n"
       "(FixedImageDimension 3)\n"
       "(MovingImageDimension 3)\n"
       "(UseDirectionCosines \"true\")\n"
       "(Registration \"MultiResolutionRegistration\")\n"
       "(FixedImagePyramid \"FixedRecursiveImagePyramid\")\n"
       "(MovingImagePyramid \"MovingRecursiveImagePyramid\")\n"
       "(Interpolator \"BSplineInterpolator\")\n"
       "(BSplineInterpolationOrder 1)\n"
       "(ResampleInterpolator \"FinalBSplineInterpolator\")\n"
       "(FinalBSplineInterpolationOrder 3)\n"
       "(Resampler \"DefaultResampler\")\n"
       "(Metric \"AdvancedMattesMutualInformation\")\n"
    << "(NumberOfHistogramBins " << o.histogram_bins << ")\n"
    << "(Optimizer \"AdaptiveStochasticGradientDescent\")\n"
       "(AutomaticParameterEstimation \"true\")\n"
       "(ImageSampler \"RandomCoordinate\")\n"
       "(NewSamplesEveryIteration \"true\")\n"
       "(ErodeMask \"false\")\n"
       "(HowToCombineTransforms \"Compose\")\n"
    << "(NumberOfResolutions " << o.resolutions << ")\n"
    << "(MaximumNumberOfIterations " << o.iterations << ")\n"
    << "(NumberOfSpatialSamples " << o.samples << ")\n"
    << "(RandomSeed " << o.random_seed << ")\n"
    << "(DefaultPixelValue 0)\n"
       "(WriteResultImage \"false\")\n"
       "(ResultImageFormat \"nii\")\n"
       "(ResultImagePixelType \"float\")\n";
  return p.str();
}

std::string rigid_parameters(const ElastixOptions& o) {
  return common_parameters(o) +
         "(Transform \"EulerTransform\")\n"
         "(AutomaticScalesEstimation \"true\")\n"
         "(AutomaticTransformInitialization \"false\")\n";
}

std::string bspline_parameters(const ElastixOptions& o) {
  std::ostringstream p;
  p.precision(17);
  p << common_parameters(o) << "(Transform \"BSplineTransform\")\n"
    << "(BSplineTransformSplineOrder 3)\n"
    << "(FinalGridSpacingInPhysicalUnits " << o.grid_spacing_mm << ")\n"
    << "(GridSpacingSchedule";
  for (int r = 0; r < o.resolutions; ++r) p << ' ' << (1 << (o.resolutions - 1 - r));
  p << ")\n";
  return p.str();
}

void write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

ForwardFromBackward forward_from_backward_field(const VectorVolume& backward_displacement_mm,
                                                const VoxelGrid& grid, double tolerance_mm,
                                                int max_iterations, int thread_count) {
  check_voxel_count(backward_displacement_mm, "backward displacement field");
  if (!(tolerance_mm > 0) || !std::isfinite(tolerance_mm))
    throw std::invalid_argument("inversion tolerance " + std::to_string(tolerance_mm) + " mm is not positive finite");
  if (max_iterations < 1) throw std::invalid_argument("inversion max iterations " + std::to_string(max_iterations) + " < 1");
  const VoxelGrid field_grid(backward_displacement_mm);
  const Eigen::Vector3d upper(static_cast<double>(field_grid.size()[0] - 1),
                              static_cast<double>(field_grid.size()[1] - 1),
                              static_cast<double>(field_grid.size()[2] - 1));
  // d at a RAS point, read at the nearest point of the box of voxel centres.
  auto d_at = [&](const Eigen::Vector3d& p_ras) {
    const Eigen::Vector3d ijk = field_grid.index_of_ras(p_ras).cwiseMax(Eigen::Vector3d::Zero()).cwiseMin(upper);
    return *sample_trilinear_at_index(backward_displacement_mm, ijk);
  };
  auto inside_box = [&](const Eigen::Vector3d& ijk) {
    for (int a = 0; a < 3; ++a) {
      const double r = std::round(ijk[a]);
      const double c = std::abs(ijk[a] - r) < kIndexSnap ? r : ijk[a];
      if (!(c >= 0.0) || c > upper[a]) return false;
    }
    return true;
  };

  ForwardFromBackward out;
  out.forward_displacement_mm = make_volume<std::array<float, 3>>(grid.size(), grid.X_ras_ijk_row_major(), {0, 0, 0});
  const std::int64_t count = grid.voxel_count();
  constexpr std::int64_t kBlock = 4096;
  const std::int64_t blocks = (count + kBlock - 1) / kBlock;
  struct BlockStats {
    std::int64_t covered = 0, unconverged = 0;
    double max_residual_mm = 0;
  };
  std::vector<BlockStats> stats(static_cast<std::size_t>(blocks));
  const std::int64_t nx = grid.size()[0], ny = grid.size()[1];
  parallel_for(count, kBlock, thread_count, [&](std::int64_t begin, std::int64_t end) {
    BlockStats& s = stats[static_cast<std::size_t>(begin / kBlock)];
    for (std::int64_t v = begin; v < end; ++v) {
      const Eigen::Vector3d ijk(static_cast<double>(v % nx), static_cast<double>((v / nx) % ny),
                                static_cast<double>(v / (nx * ny)));
      const Eigen::Vector3d x = grid.ras_of_index(ijk);
      if (!inside_box(field_grid.index_of_ras(x))) continue;
      ++s.covered;
      Eigen::Vector3d y = x;
      bool converged = false;
      for (int n = 0; n < max_iterations && !converged; ++n) {
        const Eigen::Vector3d y_next = x - d_at(y);
        converged = (y_next - y).norm() < tolerance_mm;
        y = y_next;
      }
      if (!converged) ++s.unconverged;
      s.max_residual_mm = std::max(s.max_residual_mm, (y + d_at(y) - x).norm());
      const Eigen::Vector3d u = y - x;
      out.forward_displacement_mm.voxels[static_cast<std::size_t>(v)] = {
          static_cast<float>(u[0]), static_cast<float>(u[1]), static_cast<float>(u[2])};
    }
  });
  for (const BlockStats& s : stats) {
    out.covered_voxel_count += s.covered;
    out.unconverged_voxel_count += s.unconverged;
    out.max_residual_mm = std::max(out.max_residual_mm, s.max_residual_mm);
  }
  return out;
}

ElastixResult run_elastix_reference(const ScalarVolume& mri, const ScalarVolume& bmode, const ElastixOptions& options) {
  check_options(options);
  check_voxel_count(mri, "MRI volume");
  check_voxel_count(bmode, "B-mode volume");
  const VoxelGrid mri_grid(mri);
  const VoxelGrid bmode_grid(bmode);  // validates the geometry before any file is written
  LabelVolume mask = make_volume<std::uint16_t>(bmode.size, bmode.X_ras_ijk, 0);
  std::int64_t mask_count = 0;
  for (std::size_t v = 0; v < bmode.voxels.size(); ++v) {
    if (bmode.voxels[v] > 0.0f) {
      mask.voxels[v] = 1;
      ++mask_count;
    }
  }
  if (mask_count == 0) {
    throw std::invalid_argument("B-mode volume has no voxel > 0: the fixed mask (the swept region) is empty");
  }

  const WorkFolder folder(options.work_parent, options.keep_folder);
  const fs::path& dir = folder.path();
  write_volume((dir / "fixed.nii").string(), bmode);
  write_volume((dir / "moving.nii").string(), mri);
  write_volume((dir / "mask.nii").string(), mask);
  write_text(dir / "rigid.txt", rigid_parameters(options));
  write_text(dir / "bspline.txt", bspline_parameters(options));
  const std::string threads = std::to_string(resolve_thread_count(options.thread_count));

  ElastixResult result;
  result.folder = dir.string();
  const auto t0 = std::chrono::steady_clock::now();
  run_or_throw({options.elastix_program, "-f", (dir / "fixed.nii").string(), "-m", (dir / "moving.nii").string(),
                "-fMask", (dir / "mask.nii").string(), "-p", (dir / "rigid.txt").string(), "-p",
                (dir / "bspline.txt").string(), "-out", dir.string(), "-threads", threads},
               dir, dir / "elastix.log", "elastix_console.txt");
  result.elastix_seconds = seconds_since(t0);
  result.log_tail = file_tail(dir / "elastix.log", kLogTailLines);

  const auto t1 = std::chrono::steady_clock::now();
  run_or_throw({options.transformix_program, "-def", "all", "-tp", (dir / "TransformParameters.1.txt").string(),
                "-out", dir.string(), "-threads", threads},
               dir, dir / "transformix.log", "transformix_console.txt");
  result.transformix_seconds = seconds_since(t1);

  const auto t2 = std::chrono::steady_clock::now();
  const fs::path field_path = dir / "deformationField.nii";
  if (!fs::exists(field_path)) {
    throw std::runtime_error("transformix wrote no " + field_path.string() + "; end of its log:\n" +
                             file_tail(dir / "transformix.log", kLogTailLines));
  }
  const VectorVolume backward = read_vector_volume(field_path.string());
  ForwardFromBackward forward = forward_from_backward_field(backward, mri_grid, options.inversion_tolerance_mm,
                                                            options.inversion_max_iterations, options.thread_count);
  result.inversion_seconds = seconds_since(t2);
  result.seconds = seconds_since(t0);
  result.forward_displacement_mm = std::move(forward.forward_displacement_mm);
  result.covered_voxel_count = forward.covered_voxel_count;
  result.unconverged_voxel_count = forward.unconverged_voxel_count;
  result.max_inversion_residual_mm = forward.max_residual_mm;
  return result;
}

}  // namespace brainshift
