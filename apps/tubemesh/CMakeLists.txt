add_executable(tubemesh_cli main.cpp)
set_target_properties(tubemesh_cli PROPERTIES OUTPUT_NAME tubemesh RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(tubemesh_cli PRIVATE tubemesh CLI11::CLI11 TBB::tbb)
