# One GoogleTest program; every tests/*_test.cpp is a stage's suite.
file(GLOB TUBEMESH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(tubemesh_tests ${TUBEMESH_TEST_SOURCES} test_support.cpp)
target_include_directories(tubemesh_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tubemesh_tests PRIVATE tubemesh GTest::gtest_main CGAL::CGAL
  VTK::CommonCore VTK::CommonDataModel VTK::IOXML VTK::IOGeometry VTK::IOLegacy VTK::FiltersVerdict
  ExodusII::exodus)
target_compile_definitions(tubemesh_tests PRIVATE
  TUBEMESH_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data/real"
  TUBEMESH_CLI="$<TARGET_FILE:tubemesh_cli>"
  TUBEMESH_TEST_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
add_dependencies(tubemesh_tests tubemesh_cli)
include(GoogleTest)
gtest_discover_tests(tubemesh_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Flow on the hex mesh, judged by OpenFOAM (Debian's, installed by scripts/setup.sh): steady
# laminar Hagen-Poiseuille on the straight tube; the script prints the pressure gradient's error
# and checkMesh's verdict, and fails above the given error or when the solver does not converge.
# Within 0.5 % of the analytic gradient at the defaults and with wall layers, within 0.3 % at
# --density 2 (312k cells, about 5 minutes of simpleFoam on one core).
foreach(poiseuille_case "defaults;0.5" "wall-layers;0.5;--layers;4" "density-2;0.3;--density;2"
                        "extended;0.5;--extend;2")
  list(POP_FRONT poiseuille_case poiseuille_name poiseuille_max_error)
  add_test(NAME OpenFOAM.Poiseuille.${poiseuille_name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/openfoam/poiseuille.sh $<TARGET_FILE:tubemesh_cli>
                   ${CMAKE_CURRENT_BINARY_DIR}/poiseuille/${poiseuille_name} ${poiseuille_case})
  set_tests_properties(OpenFOAM.Poiseuille.${poiseuille_name} PROPERTIES
    ENVIRONMENT "POISEUILLE_MAX_ERROR=${poiseuille_max_error}" TIMEOUT 900 COST 1000)  # long: start first
endforeach()
# The case tubemesh writes (--formats foam), run as written: checkMesh says Mesh OK, simpleFoam
# converges (every initial residual under 1e-5) and the inflow equals the outflow within 1e-6.
add_test(NAME OpenFOAM.CaseRunsAsWritten.y
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/openfoam/case.sh $<TARGET_FILE:tubemesh_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/foam-case/y)
set_tests_properties(OpenFOAM.CaseRunsAsWritten.y PROPERTIES TIMEOUT 900 COST 900)
# The same with flow extensions of 5 diameters on every end.
add_test(NAME OpenFOAM.CaseRunsAsWritten.y-extended
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/openfoam/case.sh $<TARGET_FILE:tubemesh_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/foam-case/y-extended --extend 5)
set_tests_properties(OpenFOAM.CaseRunsAsWritten.y-extended PROPERTIES TIMEOUT 900 COST 900)
# checkMesh -allGeometry -allTopology on the case written for every real model to mesh (skipped
# without ../shared): Mesh OK, the walls of type wall.
add_test(NAME OpenFOAM.CheckMeshOnTheRealModels
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/openfoam/check_real.sh $<TARGET_FILE:tubemesh_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/foam-real ${PROJECT_SOURCE_DIR}/../shared/data/real)
set_tests_properties(OpenFOAM.CheckMeshOnTheRealModels PROPERTIES TIMEOUT 1800 COST 950)
# The Abaqus / CalculiX deck (--formats inp), solved by CalculiX (Debian's calculix-ccx): the tube
# under axial pressure, the inlet's reaction equal to the load within 1e-6.
add_test(NAME CalculiX.TheTubeUnderAxialPressure
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/calculix/uniaxial.sh $<TARGET_FILE:tubemesh_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/calculix/uniaxial --levels 1)
set_tests_properties(CalculiX.TheTubeUnderAxialPressure PROPERTIES TIMEOUT 600)
# The vessel-wall mesh (--wall-thickness) solved by CalculiX: the pressurised thick-walled tube,
# every element's hoop stress (but the 6 on the three pins) within 2 % of Lame's.
add_test(NAME CalculiX.TheWallUnderInnerPressureIsLames
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/calculix/lame.sh $<TARGET_FILE:tubemesh_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/calculix/lame --wall-thickness 0.25 --wall-layers 4)
set_tests_properties(CalculiX.TheWallUnderInnerPressureIsLames PROPERTIES TIMEOUT 600)
# SIGINT and SIGTERM mid-run: exit 128 + the signal, one line, no staging folder or earlier result left.
add_test(NAME Cli.ASignalLeavesNoResultAndExits128PlusIt
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/signals.sh $<TARGET_FILE:tubemesh_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/cli/signals)
set_tests_properties(Cli.ASignalLeavesNoResultAndExits128PlusIt PROPERTIES TIMEOUT 300)
# meshio (python3-meshio) reads hex.* and wall.* (vtu, msh, inp, exo), and VTK's Exodus reader
# (python3-vtk9) the .exo files, with the report's counts and patches.
add_test(NAME Formats.MeshioReadsEveryVolumeFormat
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/formats/meshio_reads.sh $<TARGET_FILE:tubemesh_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/formats/meshio)
set_tests_properties(Formats.MeshioReadsEveryVolumeFormat PROPERTIES TIMEOUT 600)
# A vessel whose flat cap noise hid from repair ends blind, and is not pruned (sv_demo_aorta_iliac
# with numpy's noise; skipped without ../shared).
add_test(NAME Centerline.AVesselWhoseFlatCapNoiseHidStaysABranch
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/centerline/hidden_caps.sh $<TARGET_FILE:tubemesh_cli>
                 ${CMAKE_CURRENT_BINARY_DIR}/centerline/hidden_caps)
set_tests_properties(Centerline.AVesselWhoseFlatCapNoiseHidStaysABranch PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77)
# The exit-code contract under random damage to real models (fuzz/pipeline_fuzz.py): jittered
# vertices, dropped and flipped triangles; never a signal, a hang, exit 1, or exit 0 with a hex
# that VTK finds inverted.  A short run here (skipped without ../shared); the long one is in
# fuzz/README.md.
add_test(NAME PipelineFuzz.RandomDamageToRealModelsKeepsTheExitCodeContract
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/fuzz/pipeline_fuzz.py
                 --tubemesh $<TARGET_FILE:tubemesh_cli> --out ${CMAKE_CURRENT_BINARY_DIR}/pipeline-fuzz
                 --runs 6 --seed 1 --time-limit 300
                 ${PROJECT_SOURCE_DIR}/../shared/data/real/gmsh_carotid.stl
                 ${PROJECT_SOURCE_DIR}/../shared/data/real/vampy_artery_tiny.stl)
set_tests_properties(PipelineFuzz.RandomDamageToRealModelsKeepsTheExitCodeContract PROPERTIES
  TIMEOUT 1200 SKIP_RETURN_CODE 77)
