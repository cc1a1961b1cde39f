# Image processing on ITK (I/O, distance maps) and plain C++ (skeletons, vessel and
# footprint extraction). ITK include directories stay PRIVATE: ITK bundles its own Eigen
# 3.3, which must never reach a translation unit that includes the system Eigen
# (DESIGN.md section 3); the public headers include neither ITK nor Eigen.
add_library(brainshift_imaging STATIC
  image_io.cc
)
target_include_directories(brainshift_imaging PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(brainshift_imaging SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
find_package(ZLIB REQUIRED)  # checks NIfTI .nii.gz sizes (imaging/image_io.cc)
target_link_libraries(brainshift_imaging PRIVATE ${ITK_LIBRARIES} ZLIB::ZLIB)
