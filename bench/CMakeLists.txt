# Google Benchmark programs: figures, never assertions (run: build/bench/tubemesh_bench).
add_executable(tubemesh_bench stage_bench.cpp)
target_link_libraries(tubemesh_bench PRIVATE tubemesh benchmark::benchmark)
target_compile_definitions(tubemesh_bench PRIVATE TUBEMESH_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data/real")
