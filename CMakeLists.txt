cmake_minimum_required(VERSION 3.22)
project(tubemesh VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TUBEMESH_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TUBEMESH_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(TUBEMESH_BUILD_FUZZ "Build libFuzzer harnesses (needs clang)" OFF)

# Every dependency comes from a Debian package (scripts/setup.sh installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CGAL 5.5 REQUIRED)
# GLPK has no CMake package of its own; CGAL ships the find module.
list(APPEND CMAKE_MODULE_PATH ${CGAL_MODULES_DIR})
find_package(GLPK REQUIRED)
# Debian 12's OpenSubdiv package config names static libraries the package does not ship, so
# find_package(OpenSubdiv) fails; find the shared library and headers directly.
find_library(OSD_CPU_LIBRARY NAMES osdCPU REQUIRED)
find_path(OSD_INCLUDE_DIR opensubdiv/far/topologyRefiner.h REQUIRED)
add_library(OpenSubdiv::osdCPU SHARED IMPORTED)
set_target_properties(OpenSubdiv::osdCPU PROPERTIES IMPORTED_LOCATION ${OSD_CPU_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${OSD_INCLUDE_DIR})
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(VTK 9.1 REQUIRED COMPONENTS
  CommonCore CommonDataModel IOGeometry IOPLY IOXML IOLegacy FiltersVerdict)
# Exodus II (Debian's libexodusii-dev: a static C library on NetCDF, no CMake package).
find_library(EXODUS_LIBRARY NAMES exoIIv2c REQUIRED)
find_path(EXODUS_INCLUDE_DIR exodusII.h REQUIRED)
find_library(NETCDF_LIBRARY NAMES netcdf REQUIRED)
add_library(ExodusII::exodus STATIC IMPORTED)
set_target_properties(ExodusII::exodus PROPERTIES IMPORTED_LOCATION ${EXODUS_LIBRARY}
  INTERFACE_INCLUDE_DIRECTORIES ${EXODUS_INCLUDE_DIR} INTERFACE_LINK_LIBRARIES ${NETCDF_LIBRARY})

add_compile_options(-Wall -Wextra -Wpedantic)

add_subdirectory(src/tubemesh)
add_subdirectory(apps/tubemesh)

if(TUBEMESH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(TUBEMESH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
if(TUBEMESH_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
