# Image processing: ITK translation units (image_io, distance_map, intensity_threshold,
# mask_components)
# and plain C++ ones (skeleton, MRA, Doppler); probe_footprint.cc uses Eigen and core's
# k-d tree and includes no ITK. ITK include directories stay PRIVATE: ITK bundles its own
# Eigen 3.3, which must never reach a translation unit that includes the system Eigen
# (DESIGN.md section 3); the public headers include neither ITK nor Eigen.
add_library(brainshift_imaging STATIC
  distance_map.cc
  doppler_vessels.cc
  image_io.cc
  intensity_threshold.cc
  mask_components.cc
  mra_vessels.cc
  probe_footprint.cc
  vessel_skeleton.cc
  image_grid.cc
  centreline_refinement.cc
  sweep_edge.cc
  doppler_mask_centring.cc
)
target_include_directories(brainshift_imaging PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(brainshift_imaging SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
find_package(ZLIB REQUIRED)  # checks NIfTI .nii.gz sizes (imaging/image_io.cc)
# brainshift_core: the branch B-spline (core/smoothing_spline) and point decimation, plain
# interfaces whose Eigen stays inside core's own translation units.
target_link_libraries(brainshift_imaging PUBLIC brainshift_core PRIVATE ${ITK_LIBRARIES} ZLIB::ZLIB)
