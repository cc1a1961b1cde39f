#include "intraop/us_extraction.h"

#include "core/point_decimation.h"
#include "imaging/centreline_refinement.h"
#include "imaging/doppler_mask_centring.h"
#include "imaging/doppler_vessels.h"
#include "imaging/probe_footprint.h"
#include "imaging/sweep_edge.h"

#include <algorithm>
#include <chrono>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point& start) {
  const auto now = Clock::now();
  const double s = std::chrono::duration<double>(now - start).count();
  start = now;
  return s;
}

// Errors name the volume they come from (once: imaging messages may already do).
std::string named(const std::string& role, const std::string& message) {
  return message.rfind(role + ":", 0) == 0 ? message : role + ": " + message;
}

template <typename F>
auto prefixed(const std::string& role, F&& f) {
  try {
    return f();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(named(role, e.what()));
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(named(role, e.what()));
  }
}

Positions to_positions(const std::vector<std::array<double, 3>>& points, const std::vector<int>& keep) {
  Positions p(static_cast<Eigen::Index>(keep.size()), 3);
  for (std::size_t r = 0; r < keep.size(); ++r)
    for (int c = 0; c < 3; ++c) p(static_cast<Eigen::Index>(r), c) = points[keep[r]][c];
  return p;
}

std::vector<int> all_indices(std::size_t n) {
  std::vector<int> i(n);
  for (std::size_t k = 0; k < n; ++k) i[k] = static_cast<int>(k);
  return i;
}

// The sweep's edge at each decimated vessel point (imaging/sweep_edge.h), its normal set to
// 0 where the edge does not cut the point's cross-section (radius +
// intraop.doppler_edge_margin_mm).
std::vector<SweepEdgeSample> cut_edges(const SkeletonGraph& decimated, const ScalarVolume& bmode, double margin_mm,
                                       int& cut) {
  const double widest_mm = *std::max_element(decimated.radii_mm.begin(), decimated.radii_mm.end()) + margin_mm;
  std::vector<SweepEdgeSample> edge = sweep_edge_near(bmode, decimated.points_ras_mm, std::min(widest_mm + 1.0, 20.0));
  cut = 0;
  for (std::size_t n = 0; n < edge.size(); ++n) {
    if (edge[n].distance_mm < decimated.radii_mm[n] + margin_mm)
      ++cut;
    else
      edge[n].inward_ras = {0, 0, 0};
  }
  return edge;
}

// The Doppler mask the points are centred on (imaging/doppler_mask_centring.h).
struct DopplerMask {
  const ScalarVolume& volume;
  double threshold;
};

// Footprint from B-mode, then both point sets decimated (§5.2.2-5.2.3); with a Doppler
// mask, the vessel points the sweep's edge cuts are marked (UsData) and all are centred on it.
void add_footprint_and_decimate(UsExtraction& x, const ScalarVolume& bmode, const Parameters& parameters,
                                const std::optional<std::array<double, 3>>& probe_origin_ras_mm,
                                const std::optional<DopplerMask>& doppler, Clock::time_point& start) {
  const IntraopParameters& ip = parameters.intraop;
  FootprintOptions footprint_options;
  if (ip.bmode_threshold > 0) footprint_options.threshold = static_cast<float>(ip.bmode_threshold);
  footprint_options.probe_origin_ras_mm = probe_origin_ras_mm;
  if (!probe_origin_ras_mm && ip.probe_face == 1 && bmode.voxel_count() > 0) {
    // One voxel above the centre of the k = 0 face: the probe side of a probe-aligned grid.
    footprint_options.probe_origin_ras_mm = bmode.ras_of_index(0.5 * static_cast<double>(bmode.size[0] - 1),
                                                               0.5 * static_cast<double>(bmode.size[1] - 1), -1.0);
  }
  const FootprintResult footprint = prefixed("B-mode volume", [&] { return extract_probe_footprint(bmode, footprint_options); });
  x.bmode_threshold = footprint.threshold;
  x.bmode_automatic = footprint.automatic;
  {
    std::ostringstream s;
    s << footprint.points_ras_mm.size() << " footprint samples (" << footprint.components << " components); threshold "
      << footprint.threshold << (footprint.automatic ? " (automatic)" : " (operator)");
    x.stages.push_back({"footprint", seconds_since(start), s.str()});
  }

  const SkeletonGraph decimated = decimate_skeleton(x.vessels, parameters.constraints.vessel_decimation_mm);
  x.data.vessel_points_mm = to_positions(decimated.points_ras_mm, all_indices(decimated.points_ras_mm.size()));
  x.data.footprint_dense_mm = to_positions(footprint.points_ras_mm, all_indices(footprint.points_ras_mm.size()));
  x.data.footprint_mm =
      to_positions(footprint.points_ras_mm, decimate_points(footprint.points_ras_mm, parameters.constraints.footprint_decimation_mm));
  {
    std::ostringstream s;
    s << x.data.vessel_points_mm.rows() << " vessel points (1 / " << parameters.constraints.vessel_decimation_mm
      << " mm), " << x.data.footprint_mm.rows() << " footprint points (1 / "
      << parameters.constraints.footprint_decimation_mm << " mm)";
    x.stages.push_back({"decimation", seconds_since(start), s.str()});
  }
  if (!doppler || decimated.points_ras_mm.empty()) return;
  std::vector<SweepEdgeSample> edge(decimated.points_ras_mm.size());  // not cut
  if (ip.doppler_edge_one_sided == 1 && decimated.radii_mm.size() == decimated.points_ras_mm.size()) {
    int cut = 0;
    edge = cut_edges(decimated, bmode, ip.doppler_edge_margin_mm, cut);
    x.data.vessel_edge_normals = Positions::Zero(static_cast<Eigen::Index>(edge.size()), 3);
    for (std::size_t n = 0; n < edge.size(); ++n)
      for (int c = 0; c < 3; ++c) x.data.vessel_edge_normals(static_cast<Eigen::Index>(n), c) = edge[n].inward_ras[c];
    std::ostringstream s;
    s << cut << " of " << decimated.points_ras_mm.size() << " vessel points cut by the sweep's edge (radius + "
      << ip.doppler_edge_margin_mm << " mm): one-sided across it";
    x.stages.push_back({"sweep edge", seconds_since(start), s.str()});
  }
  if (!(ip.doppler_mask_centring_radius_mm > 0) && !(ip.doppler_edge_centring_radius_mm > 0)) return;
  DopplerMaskCentringParameters centring;
  centring.whole_radius_mm = ip.doppler_mask_centring_radius_mm;
  centring.cut_radius_mm = ip.doppler_edge_centring_radius_mm;
  DopplerMaskCentringReport report;
  const std::vector<std::array<double, 3>> centred = prefixed("Doppler volume", [&] {
    return centre_on_doppler_mask(doppler->volume, doppler->threshold, decimated.points_ras_mm, edge, centring, &report);
  });
  x.data.vessel_points_mm = to_positions(centred, all_indices(centred.size()));
  std::ostringstream s;
  s << report.whole_moved << " of " << report.whole << " vessel points moved to the middle of their Doppler mask (mean "
    << report.whole_mean_move_mm << " mm), " << report.cut_moved << " of " << report.cut
    << " cut ones along the edge (mean " << report.cut_mean_move_mm << " mm)";
  x.stages.push_back({"mask centring", seconds_since(start), s.str()});
}

}  // namespace

UsExtraction extract_us_data(const ScalarVolume& doppler, const ScalarVolume& bmode, const Parameters& parameters,
                             const std::optional<std::array<double, 3>>& probe_origin_ras_mm) {
  parameters.validate();
  const IntraopParameters& ip = parameters.intraop;
  UsExtraction x;
  auto start = Clock::now();

  DopplerExtractionOptions vessel_options;
  if (ip.doppler_threshold > 0) vessel_options.threshold = static_cast<float>(ip.doppler_threshold);
  vessel_options.refinement = centreline_refinement_of_radius(ip.doppler_centreline_radius_mm);
  DopplerExtractionReport vessel_report;
  x.vessels = prefixed("Doppler volume", [&] { return extract_doppler_vessels(doppler, vessel_options, &vessel_report); });
  x.doppler_threshold = vessel_report.threshold;
  x.doppler_automatic = vessel_report.automatic;
  {
    std::ostringstream s;
    s << x.vessels.points_ras_mm.size() << " skeleton points, " << vessel_report.branches << " branches, "
      << vessel_report.junctions << " junctions; threshold " << vessel_report.threshold
      << (vessel_report.automatic ? " (automatic)" : " (operator)");
    if (vessel_options.refinement) {
      s << "; " << vessel_report.refinement.moved << " centreline points refined, mean move "
        << vessel_report.refinement.mean_move_mm << " mm";
    }
    x.stages.push_back({"vessels", seconds_since(start), s.str()});
  }

  add_footprint_and_decimate(x, bmode, parameters, probe_origin_ras_mm, DopplerMask{doppler, x.doppler_threshold}, start);
  return x;
}

UsExtraction extract_us_data(const SkeletonGraph& us_vessels, const ScalarVolume& bmode, const Parameters& parameters,
                             const std::optional<std::array<double, 3>>& probe_origin_ras_mm) {
  parameters.validate();
  UsExtraction x;
  auto start = Clock::now();
  x.vessels = us_vessels;
  x.doppler_automatic = false;
  x.stages.push_back({"vessels", seconds_since(start),
                      std::to_string(us_vessels.points_ras_mm.size()) + " skeleton points given (no Doppler extraction)"});
  add_footprint_and_decimate(x, bmode, parameters, probe_origin_ras_mm, std::nullopt, start);
  return x;
}


}  // namespace brainshift
