# One library; every stage is a folder under src/tubemesh/.
file(GLOB_RECURSE TUBEMESH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(tubemesh ${TUBEMESH_SOURCES})
target_include_directories(tubemesh PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_include_directories(tubemesh SYSTEM PRIVATE ${GLPK_INCLUDE_DIR})
target_compile_definitions(tubemesh PUBLIC TUBEMESH_VERSION="${PROJECT_VERSION}"
  CGAL_DISABLE_ROUNDING_MATH_CHECK)
target_link_libraries(tubemesh
  PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE CGAL::CGAL TBB::tbb ZLIB::ZLIB ${GLPK_LIBRARIES} OpenSubdiv::osdCPU ExodusII::exodus
    VTK::CommonCore VTK::CommonDataModel VTK::IOGeometry VTK::IOPLY VTK::IOXML VTK::IOLegacy)
