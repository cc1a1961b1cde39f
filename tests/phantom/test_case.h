// An ellipsoid phantom case shared by the phantom tests (anatomy, tumor, tree, ground
// truth), built once per test binary and per seed.
#pragma once

#include "preop/phantom/ground_truth_simulation.h"
#include "preop/phantom/vascular_tree.h"
#include "test_anatomy.h"

#include <map>
#include <memory>

namespace brainshift::test {

struct SimulatedCase {
  Anatomy anatomy;
  Tumor tumor;
  SkeletonGraph tree;
  std::unique_ptr<GroundTruth> truth;
};

// Ground-truth options of the tests: those of the ellipsoid case (seconds per case).
inline GroundTruthOptions test_ground_truth_options() {
  GroundTruthOptions o;
  o.mesh_spacing_mm = 4.0;  // the ellipsoid case default (phantom_case.cc)
  return o;
}

inline const SimulatedCase& simulated_case(std::uint64_t seed) {
  static std::map<std::uint64_t, std::unique_ptr<SimulatedCase>> cache;
  auto& slot = cache[seed];
  if (!slot) {
    slot = std::make_unique<SimulatedCase>();
    slot->anatomy = ellipsoid_anatomy();
    slot->tumor = insert_tumor(slot->anatomy, TumorSite::kFrontal, {}, seed);
    slot->tree = grow_vascular_tree(slot->anatomy, slot->tumor, {}, seed);
    slot->truth = std::make_unique<GroundTruth>(
        simulate_brain_shift(slot->anatomy, slot->tumor, test_ground_truth_options(), seed));
  }
  return *slot;
}

}  // namespace brainshift::test
