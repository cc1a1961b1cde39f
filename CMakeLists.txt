# brainshift: intraoperative brain-shift compensation service (Morin et al. 2017).
# Pitfalls of this stack are listed in ../shared/DESIGN.md section 3.
cmake_minimum_required(VERSION 3.25)
project(brainshift VERSION 0.1.0 LANGUAGES C CXX)  # C: ITK's HDF5 module needs it

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

option(BRAINSHIFT_PROTOCOL_ONLY "Build only protocol/ and its tests (clang, fuzzing, sanitizers)" OFF)
option(BRAINSHIFT_WITH_PROTOCOL "Build protocol/ and its tests" ON)

find_package(OpenIGTLink REQUIRED)
# OpenIGTLink 1.11 exports variables only; do not include its USE_FILE (it adds
# -ftemplate-depth-50 -fno-tree-vectorize globally).
add_library(OpenIGTLink::OpenIGTLink INTERFACE IMPORTED)
target_include_directories(OpenIGTLink::OpenIGTLink INTERFACE ${OpenIGTLink_INCLUDE_DIRS})
target_link_directories(OpenIGTLink::OpenIGTLink INTERFACE ${OpenIGTLink_LIBRARY_DIRS})
target_link_libraries(OpenIGTLink::OpenIGTLink INTERFACE ${OpenIGTLink_LIBRARIES})

find_package(Catch2 2 REQUIRED)
include(CTest)
include(Catch)
enable_testing()

if(BRAINSHIFT_PROTOCOL_ONLY)
  add_subdirectory(protocol)
  add_subdirectory(tests/protocol)
  return()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(PkgConfig REQUIRED)
# CHOLMOD (SuiteSparse) for the sparse Cholesky of K0: 18x faster than Eigen's
# SimplicialLDLT on a 4 mm brain mesh (DESIGN.md section 8).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
add_library(SuiteSparse::CHOLMOD INTERFACE IMPORTED)
target_include_directories(SuiteSparse::CHOLMOD INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(SuiteSparse::CHOLMOD INTERFACE ${CHOLMOD_LIBRARY})
find_package(Threads REQUIRED)
# Dense Cholesky of the constraint subspace (dpotrf), provided by OpenBLAS's LAPACK.
find_package(LAPACK REQUIRED)
# ITK (image I/O and image filters), VTK (surface files, decimation), CGAL (Mesh_3).
# ITK bundles its own Eigen 3.3 under the system Eigen's include guard: ITK code lives in
# its own files and targets and never includes core/ headers that pull in Eigen. Its
# include directories and libraries are attached per target (no ITK_USE_FILE), and the
# image-I/O factories are registered explicitly in imaging/image_io.cc.
find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIONIFTI ITKIOMeta
             ITKIONRRD ITKImageFunction ITKTransform ITKDistanceMap ITKThresholding
             ITKImageGrid ITKSmoothing ITKImageStatistics ITKImageIntensity ITKConnectedComponents)
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel IOXML IOLegacy
             FiltersCore FiltersGeneral)
find_package(CGAL REQUIRED COMPONENTS ImageIO)
enable_testing()  # find_package(CGAL) turned BUILD_TESTING off

add_subdirectory(core)
add_subdirectory(reconstruction)
add_subdirectory(imaging)
add_subdirectory(preop)
add_subdirectory(preop/phantom)
add_subdirectory(intraop)
if(BRAINSHIFT_WITH_PROTOCOL)
  add_subdirectory(protocol)
  add_subdirectory(server)
  add_subdirectory(cli)  # the daemon commands need protocol/ and server/
endif()
add_subdirectory(tests)
