# Google Benchmark programs: figures, never assertions (run: build/bench/tubemesh_bench).
add_executable(tubemesh_bench stage_bench.cpp)
target_link_libraries(tubemesh_bench PRIVATE tubemesh benchmark::benchmark)
target_compile_definitions(tubemesh_bench PRIVATE TUBEMESH_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data/real")

# Au et al. 2008 skeleton by mesh contraction vs CGAL's mean-curvature-flow skeleton: a
# measurement program (run: build/bench/tubemesh_au2008 FILE...; see bench/au2008/README.md).
# SuiteSparse (libsuitesparse-dev) ships no CMake package on Debian 12, hence find_library.
find_library(TUBEMESH_CHOLMOD_LIBRARY cholmod)
find_path(TUBEMESH_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
if(TUBEMESH_CHOLMOD_LIBRARY AND TUBEMESH_CHOLMOD_INCLUDE_DIR)
  add_executable(tubemesh_au2008 au2008/au2008_contraction.cpp)
  target_include_directories(tubemesh_au2008 PRIVATE ${TUBEMESH_CHOLMOD_INCLUDE_DIR})
  target_link_libraries(tubemesh_au2008 PRIVATE tubemesh CGAL::CGAL ${TUBEMESH_CHOLMOD_LIBRARY})
else()
  message(STATUS "CHOLMOD not found: the Au et al. 2008 comparison (tubemesh_au2008) is not built")
endif()

# The whole pipeline in child processes, for the two programs below.
add_library(tubemesh_bench_child STATIC child_process.cpp)
target_link_libraries(tubemesh_bench_child PUBLIC tubemesh)

# Our Tables 1 and 2: the whole pipeline on every real model and the synthetic examples, a
# Markdown table on stdout (run: make tables).
add_executable(tubemesh_tables tables.cpp)
target_link_libraries(tubemesh_tables PRIVATE tubemesh_bench_child)
target_compile_definitions(tubemesh_tables PRIVATE TUBEMESH_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data/real")

# The robustness sweep: 200 random trees with n-furcations, loops and aneurysms through the whole
# pipeline, a Markdown summary on stdout (run: make sweep).
add_executable(tubemesh_sweep sweep.cpp sweep_report.cpp)
target_link_libraries(tubemesh_sweep PRIVATE tubemesh_bench_child)
