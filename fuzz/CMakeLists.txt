# libFuzzer harnesses, one per reader format (see fuzz/README.md).
# The library is instrumented for coverage + ASan + UBSan; each harness links libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "TUBEMESH_BUILD_FUZZ needs clang (libFuzzer); configure with "
    "-DCMAKE_CXX_COMPILER=clang++ (found ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER})")
endif()

set(TUBEMESH_FUZZ_SANITIZERS address,undefined)
# UB must abort so that libFuzzer records the input instead of printing and going on.
target_compile_options(tubemesh PRIVATE
  -fsanitize=fuzzer-no-link,${TUBEMESH_FUZZ_SANITIZERS} -fno-sanitize-recover=all -fno-omit-frame-pointer)
# Everything linking the instrumented library (CLI, tests, harnesses) needs the sanitizer runtimes.
target_link_options(tubemesh INTERFACE -fsanitize=${TUBEMESH_FUZZ_SANITIZERS})

set(TUBEMESH_FUZZ_FORMATS stl obj ply off vtp vtk msh)
foreach(format IN LISTS TUBEMESH_FUZZ_FORMATS)
  add_executable(fuzz_${format} fuzz_${format}.cpp fuzz_support.cpp)
  target_include_directories(fuzz_${format} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(fuzz_${format} PRIVATE
    -fsanitize=fuzzer,${TUBEMESH_FUZZ_SANITIZERS} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer,${TUBEMESH_FUZZ_SANITIZERS})
  target_link_libraries(fuzz_${format} PRIVATE tubemesh)
  set_target_properties(fuzz_${format} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endforeach()

# Writes the seed corpora fuzz/seeds/<format>/ (run by hand; the seeds are committed).
add_executable(fuzz_make_seeds make_seeds.cpp)
target_link_libraries(fuzz_make_seeds PRIVATE tubemesh
  VTK::CommonCore VTK::CommonDataModel VTK::IOGeometry VTK::IOPLY VTK::IOXML VTK::IOLegacy)
