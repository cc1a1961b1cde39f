// A synthetic vascular tree around the tumor, the ground truth of MRA vessel extraction
// (§5.1.4-5.1.5) and the source of the Doppler vessels: grown by space colonization
// (Runions et al. 2007) inside the brain, with radii by Murray's law.
//
// Attractors: attractor_count points drawn uniformly in the cerebrum (label kBrain, the
// tumor's hemisphere) within region_radius_mm of the tumor centre, a fraction of them in
// a shell of shell_mm around the tumor surface (tumors draw vessels). Roots: one deep
// root (the region point nearest the cerebrum centre) and root_count - 1 cortical roots
// on the brain surface at the region's rim. Each iteration every live attractor pulls
// its nearest node; a pulled node grows a child step_mm along the mean pull direction
// (plus a seeded jitter), if the child lies in kBrain tissue with tissue 1 mm around it
// along the six axes; attractors within kill_radius_mm of a node die. Growth stops when
// no node grows. Twigs shorter than min_twig_mm are pruned. Radii: leaves leaf_radius_mm,
// parent^3 = sum child^3 (Murray 1926), capped at max_radius_mm.
// Output: a SkeletonGraph in RAS mm, nodes step_mm apart, edges parent-child.
#pragma once

#include "core/skeleton_graph.h"
#include "preop/phantom/anatomy.h"
#include "preop/phantom/tumor.h"

#include <cstdint>

namespace brainshift {

struct VascularTreeOptions {
  int attractor_count = 1400;
  double region_radius_mm = 40;
  double shell_fraction = 0.3;  // of the attractors, in the shell around the tumor
  double shell_mm = 6;
  int root_count = 3;           // >= 1
  double step_mm = 1.0;
  double kill_radius_mm = 3.0;
  double jitter = 0.25;         // sd of the random direction change per step (unit-free)
  double min_twig_mm = 4.0;
  double leaf_radius_mm = 0.5;
  double max_radius_mm = 2.0;
  int max_nodes = 8000;
};

// Throws std::invalid_argument on bad options, std::runtime_error when no attractor or
// root fits in the brain.
SkeletonGraph grow_vascular_tree(const Anatomy& anatomy, const Tumor& tumor, const VascularTreeOptions& options,
                                 std::uint64_t seed);

// Node degrees (number of incident edges) of a graph.
std::vector<int> node_degrees(const SkeletonGraph& graph);

}  // namespace brainshift
