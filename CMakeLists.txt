cmake_minimum_required(VERSION 3.16)
project(cutflow VERSION 0.1.0 LANGUAGES CXX)

# Defaults ON only when cutflow is the top-level project (libigl's approach).
set(CUTFLOW_TOPLEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(CUTFLOW_TOPLEVEL ON)
endif()
option(CUTFLOW_BUILD_TESTS "Build the doctest suite" ${CUTFLOW_TOPLEVEL})
option(CUTFLOW_BUILD_CLI "Build the cutflow command-line tool" ${CUTFLOW_TOPLEVEL})
option(CUTFLOW_BUILD_EXAMPLES "Build the examples" ${CUTFLOW_TOPLEVEL})
option(CUTFLOW_BUILD_BENCHMARKS "Build the benchmarks" ${CUTFLOW_TOPLEVEL})
option(CUTFLOW_WITH_CHOLMOD "Use CHOLMOD (SuiteSparse) when found" ON)
option(CUTFLOW_WARNINGS_AS_ERRORS "Treat compiler warnings as errors" OFF)
option(CUTFLOW_SANITIZE "Build everything with AddressSanitizer + UBSan (see scripts/sanitize.sh)" OFF)
option(CUTFLOW_BUILD_FUZZERS "Build libFuzzer targets (clang only; see scripts/fuzz.sh)" OFF)

# Sanitizers apply to every target, so that the library, the CLI and the tests agree.
if(CUTFLOW_SANITIZE)
  set(CUTFLOW_SANITIZE_FLAGS -fsanitize=address,undefined -fno-omit-frame-pointer
                             -fno-sanitize-recover=undefined)
  add_compile_options(${CUTFLOW_SANITIZE_FLAGS})
  add_link_options(${CUTFLOW_SANITIZE_FLAGS})
endif()
# Fuzzers: coverage instrumentation + ASan on everything; only the fuzz targets link libFuzzer.
if(CUTFLOW_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CUTFLOW_BUILD_FUZZERS needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address)
endif()

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)

find_package(CGAL REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Boost REQUIRED COMPONENTS iostreams)
find_package(ZLIB REQUIRED)
if(CUTFLOW_WITH_CHOLMOD)
  find_package(CHOLMOD)
  if(NOT CHOLMOD_FOUND)
    message(STATUS "cutflow: CHOLMOD not found, using Eigen's SimplicialLDLT")
  endif()
endif()

include(vendor_three_js)  # report.html's assets: CUTFLOW_REPORT_ASSETS_CPP
# pattern.pdf: librsvg renders the pattern's SVG pages onto a cairo PDF surface (optional).
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(CUTFLOW_RSVG IMPORTED_TARGET librsvg-2.0 cairo-pdf)
endif()
if(NOT CUTFLOW_RSVG_FOUND)
  message(WARNING "cutflow: librsvg-2.0/cairo-pdf not found (scripts/setup.sh installs librsvg2-dev): no pattern.pdf")
endif()
add_library(cutflow
  src/core/errors.cpp
  src/core/json_writer.cpp
  src/core/atomic_file.cpp
  src/core/vertex_values_file.cpp
  src/core/json_reader.cpp
  src/mesh/load_mesh.cpp
  src/mesh/read_polygon_soup.cpp
  src/mesh/read_obj.cpp
  src/mesh/read_off.cpp
  src/mesh/read_ply.cpp
  src/mesh/read_stl.cpp
  src/mesh/repair_soup.cpp
  src/mesh/mesh_report.cpp
  src/geometry/triangle_mesh.cpp
  src/mesh/mesh_conversion.cpp
  src/mesh/mesh_quality.cpp
  src/mesh/remesh.cpp
  src/mesh/adaptive_remesh.cpp
  src/geometry/operators.cpp
  src/geometry/curvature.cpp
  src/geometry/edge_graph.cpp
  src/geometry/topology.cpp
  src/solve/linear_solver.cpp
  src/cut/extract_cut_mesh.cpp
  src/cut/cut_surface_mesh.cpp
  src/solve/dirichlet_solver.cpp
  src/solve/yamabe.cpp
  src/solve/multi_yamabe.cpp
  src/redistance/redistance.cpp
  src/flow/initialize.cpp
  src/flow/smooth_along_cut.cpp
  src/flow/distortion_energy.cpp
  src/flow/length_smoothing.cpp
  src/flow/step_control.cpp
  src/flow/vertex_penalty.cpp
  src/flow/visibility.cpp
  src/flow/symmetry.cpp
  src/geometry/closest_point.cpp
  src/geometry/transfer_fields.cpp
  src/flow/density.cpp
  src/flow/one_sided_patch.cpp
  src/flow/flow_options.cpp
  src/levelset/init_spec.cpp
  src/levelset/multi_level_set.cpp
  src/cut/extract_multi_cut_mesh.cpp
  src/flow/multi_region_flow.cpp
  src/flow/nucleation.cpp
  src/flow/distortion_target.cpp
  src/flow/penalized_start.cpp
  src/flow/write_outputs.cpp
  src/flatten/split_patches.cpp
  src/flatten/cut_to_disk.cpp
  src/flatten/edge_paths.cpp
  src/flatten/flatten_disk.cpp
  src/flatten/discrete_conformal.cpp
  src/flatten/intrinsic_conformal.cpp
  src/flatten/untangle_map.cpp
  src/flatten/lift_degenerate_faces.cpp
  src/flatten/conformal_newton.cpp
  src/flatten/layout_charts.cpp
  src/flatten/distortion_metrics.cpp
  src/flatten/flatten_cut.cpp
  src/flatten/isometric_map.cpp
  src/flatten/glue_charts.cpp
  src/flatten/split_chart.cpp
  src/flatten/chart_report.cpp
  src/flatten/write_pattern.cpp
  src/flatten/pattern_pages.cpp
  src/flatten/place_labels.cpp
  src/flatten/write_preview.cpp
  src/flatten/pack_atlas.cpp
  src/flatten/write_pattern_pdf.cpp
  src/report/write_report_html.cpp
  ${CUTFLOW_REPORT_ASSETS_CPP}
  src/api/run.cpp
  src/api/preprocess.cpp
  src/api/carry_uv.cpp
  src/api/output_on_input.cpp
  src/api/tiny_charts.cpp
  src/api/outputs.cpp
)
add_library(cutflow::cutflow ALIAS cutflow)
# Position-independent, so that the Python module can link the same static library (CGAL's
# thread-locals need -fPIC in a shared object); one build of the sources serves every user.
set_target_properties(cutflow PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(cutflow PRIVATE ${PROJECT_SOURCE_DIR}/src/report)  # report_assets.h
if(CUTFLOW_RSVG_FOUND)
  target_link_libraries(cutflow PRIVATE PkgConfig::CUTFLOW_RSVG)
  target_compile_definitions(cutflow PRIVATE CUTFLOW_HAS_RSVG)
endif()
target_compile_features(cutflow PUBLIC cxx_std_17)
target_include_directories(cutflow PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(cutflow PUBLIC CGAL::CGAL Eigen3::Eigen PRIVATE Boost::iostreams ZLIB::ZLIB)
if(CHOLMOD_FOUND)
  target_link_libraries(cutflow PRIVATE CHOLMOD::CHOLMOD)
  target_compile_definitions(cutflow PRIVATE CUTFLOW_HAS_CHOLMOD)
  target_link_libraries(cutflow PRIVATE ${CMAKE_DL_LIBS})
endif()

set(CUTFLOW_WARNING_FLAGS -Wall -Wextra -Wpedantic)
if(CUTFLOW_WARNINGS_AS_ERRORS)
  list(APPEND CUTFLOW_WARNING_FLAGS -Werror)
endif()
target_compile_options(cutflow PRIVATE ${CUTFLOW_WARNING_FLAGS})
target_compile_definitions(cutflow PRIVATE CUTFLOW_VERSION="${PROJECT_VERSION}")

if(CUTFLOW_BUILD_CLI)
  add_executable(cutflow_cli src/cli/main.cpp src/cli/info_command.cpp src/cli/flow_command.cpp
                             src/cli/cli_args.cpp src/cli/batch_command.cpp
                             src/cli/batch_summary.cpp)
  set_target_properties(cutflow_cli PROPERTIES OUTPUT_NAME cutflow)
  target_compile_definitions(cutflow_cli PRIVATE CUTFLOW_VERSION="${PROJECT_VERSION}")
  target_link_libraries(cutflow_cli PRIVATE cutflow)
  target_compile_options(cutflow_cli PRIVATE ${CUTFLOW_WARNING_FLAGS})
endif()

if(CUTFLOW_BUILD_TESTS)
  enable_testing()
  find_package(doctest REQUIRED)
  add_executable(cutflow_tests
    test/main.cpp
    test/support/mesh_generators.cpp
    test/mesh/test_load_mesh.cpp
    test/mesh/test_remesh.cpp
    test/mesh/test_adaptive_remesh.cpp
    test/geometry/test_operators.cpp
    test/solve/test_linear_solver.cpp
    test/solve/test_dirichlet_solver.cpp
    test/cut/test_extract_cut_mesh.cpp
    test/solve/test_yamabe.cpp
    test/redistance/test_redistance.cpp
    test/flow/test_cut_flow.cpp
    test/flow/test_vertex_penalty.cpp
    test/flow/test_seam_control.cpp
    test/flow/test_multi_region_flow.cpp
    test/flow/test_two_region_descent.cpp
    test/flow/test_distortion_energy.cpp
    test/flow/test_step_control.cpp
    test/flow/test_length_gradient.cpp
    test/flow/test_step_progress.cpp
    test/flow/test_distortion_target.cpp
    test/flow/test_best_state.cpp
    test/flow/test_nucleation.cpp
    test/flow/test_density.cpp
    test/levelset/test_init_spec.cpp
    test/levelset/test_level_set_scans.cpp
    test/cli/test_cli.cpp
    test/cli/test_cli_args.cpp
    src/cli/cli_args.cpp
    test/cli/test_cli_flow.cpp
    test/cli/test_cli_seam_control.cpp
    test/cli/test_batch.cpp
    test/support/cli_runner.cpp
    test/support/xml_check.cpp
    test/support/obj_uv_check.cpp
    test/cli/test_flow_all_meshes.cpp
    test/flatten/test_flatten.cpp
    test/flatten/test_flatten_split.cpp
    test/flatten/test_isometric_map.cpp
    test/flatten/test_glue_charts.cpp
    test/flatten/test_discrete_conformal.cpp
    test/flatten/test_lift_degenerate_faces.cpp
    test/flatten/test_pattern_svg.cpp
    test/api/test_api.cpp
    test/api/test_tiny_charts.cpp
    test/api/test_carry_uv.cpp
    test/report/test_report_html.cpp
    test/flatten/test_pack_atlas.cpp
    test/report/test_report_browser.cpp
    test/support/png_read.cpp
  )
  target_include_directories(cutflow_tests PRIVATE test src/cli)  # src/cli: the option parser
  # Every test file (test_*.cpp) starts in the doctest suite `fast` (test/support/default_suite.h).
  get_target_property(cutflow_test_sources cutflow_tests SOURCES)
  list(FILTER cutflow_test_sources INCLUDE REGEX "/test_[^/]*\\.cpp$")
  set_source_files_properties(${cutflow_test_sources} PROPERTIES
    COMPILE_OPTIONS "-include;${PROJECT_SOURCE_DIR}/test/support/default_suite.h")
  target_link_libraries(cutflow_tests PRIVATE cutflow doctest::doctest)
  target_compile_definitions(cutflow_tests PRIVATE
    CUTFLOW_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared"
    CUTFLOW_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/test/data"
    CUTFLOW_EXAMPLES_DATA_DIR="${PROJECT_SOURCE_DIR}/examples/data"
    CUTFLOW_CLI_PATH="$<TARGET_FILE:cutflow_cli>")
  add_dependencies(cutflow_tests cutflow_cli)
  # The Slurm recipe on a real one-node Slurm (scripts/slurm; root only, skipped otherwise).
  add_test(NAME slurm_array_batch
           COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/slurm/test_slurm.sh $<TARGET_FILE:cutflow_cli>
                   ${PROJECT_SOURCE_DIR}/../shared/meshes)
  set_tests_properties(slurm_array_batch PROPERTIES LABELS "slurm;slow" SKIP_RETURN_CODE 77
                       TIMEOUT 600)
  # One CTest test per doctest case, labelled by its doctest suite: `fast` or `slow`.
  include(doctest)
  doctest_discover_tests(cutflow_tests PROPERTIES TIMEOUT 1500)
  set(cutflow_test_labels ${CMAKE_CURRENT_BINARY_DIR}/cutflow_tests_labels.cmake)
  add_custom_command(TARGET cutflow_tests POST_BUILD
    COMMAND ${CMAKE_COMMAND} -DTESTS=$<TARGET_FILE:cutflow_tests> -DOUT=${cutflow_test_labels}
            -P ${PROJECT_SOURCE_DIR}/cmake/label_doctest_cases.cmake VERBATIM)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/cutflow_tests_labels_include.cmake
       "if(EXISTS \"${cutflow_test_labels}\")\n  include(\"${cutflow_test_labels}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES
               ${CMAKE_CURRENT_BINARY_DIR}/cutflow_tests_labels_include.cmake)
  # Fails when a test has neither label (a case outside both suites, or a name CTest mangles).
  add_test(NAME every_test_is_labelled_fast_or_slow
           COMMAND ${CMAKE_CTEST_COMMAND} --test-dir ${CMAKE_BINARY_DIR} -N -LE "^(fast|slow)$")
  set_tests_properties(every_test_is_labelled_fast_or_slow PROPERTIES LABELS fast
                       FAIL_REGULAR_EXPRESSION "Test +#")
endif()

if(CUTFLOW_BUILD_EXAMPLES)
  foreach(example 01_tennis_ball 02_volleyball)
    add_executable(${example} examples/${example}.cpp examples/icosphere.cpp)
    target_link_libraries(${example} PRIVATE cutflow)
  endforeach()
  add_executable(03_leather_chair examples/03_leather_chair.cpp)
  target_link_libraries(03_leather_chair PRIVATE cutflow)
  add_executable(00_one_call examples/00_one_call.cpp)
  target_link_libraries(00_one_call PRIVATE cutflow)
  foreach(example 04_hidden_seams 05_symmetric_panels 06_painted)  # seam control (issue 19)
    add_executable(${example} examples/${example}.cpp)
    target_link_libraries(${example} PRIVATE cutflow)
  endforeach()
  foreach(example 07_bandage 08_space_filling 09_cooling_channel)  # issue 20
    add_executable(${example} examples/${example}.cpp)
    target_link_libraries(${example} PRIVATE cutflow)
  endforeach()
  if(CUTFLOW_BUILD_TESTS)
    add_test(NAME example_00_one_call COMMAND 00_one_call ${PROJECT_SOURCE_DIR}/examples/data/spot.obj
             ${CMAKE_BINARY_DIR}/example_00_out)
    set_tests_properties(example_00_one_call PROPERTIES LABELS fast TIMEOUT 300)
    # The examples check themselves (exit 1 if the flow did not lower the energy); 01 takes ~20 s,
    # 03 reads a shared mesh: both slow.
    add_test(NAME example_01_tennis_ball COMMAND 01_tennis_ball ${CMAKE_BINARY_DIR}/example_01_out)
    add_test(NAME example_02_volleyball COMMAND 02_volleyball ${CMAKE_BINARY_DIR}/example_02_out)
    add_test(NAME example_03_leather_chair COMMAND 03_leather_chair
             ${PROJECT_SOURCE_DIR}/../shared/meshes/oak_chair.obj ${CMAKE_BINARY_DIR}/example_03_out)
    set_tests_properties(example_01_tennis_ball example_03_leather_chair PROPERTIES LABELS slow TIMEOUT 600)
    set_tests_properties(example_02_volleyball PROPERTIES LABELS fast TIMEOUT 300)
    # Seam control: each runs the flow twice (with and without the control) and checks the
    # issue's target on the outputs; all slow.
    add_test(NAME example_04_hidden_seams COMMAND 04_hidden_seams
             ${PROJECT_SOURCE_DIR}/examples/data/spot.obj ${CMAKE_BINARY_DIR}/example_04_out)
    add_test(NAME example_05_symmetric_panels COMMAND 05_symmetric_panels
             ${PROJECT_SOURCE_DIR}/../shared/meshes/oak_chair.obj ${CMAKE_BINARY_DIR}/example_05_out)
    add_test(NAME example_06_painted COMMAND 06_painted
             ${PROJECT_SOURCE_DIR}/examples/data/spot.obj ${CMAKE_BINARY_DIR}/example_06_out)
    set_tests_properties(example_04_hidden_seams example_05_symmetric_panels example_06_painted
                         PROPERTIES LABELS slow TIMEOUT 900)
    # Bandage, space-filling and cooling-channel curves (issue 20): each checks the issue's
    # target on its outputs; all slow.
    add_test(NAME example_07_bandage COMMAND 07_bandage
             ${PROJECT_SOURCE_DIR}/../shared/meshes/male_body_f10000.obj ${CMAKE_BINARY_DIR}/example_07_out)
    add_test(NAME example_08_space_filling COMMAND 08_space_filling
             ${PROJECT_SOURCE_DIR}/examples/data/spot.obj ${CMAKE_BINARY_DIR}/example_08_out)
    add_test(NAME example_09_cooling_channel COMMAND 09_cooling_channel
             ${PROJECT_SOURCE_DIR}/../shared/meshes/hemisphere.obj ${CMAKE_BINARY_DIR}/example_09_out)
    set_tests_properties(example_07_bandage example_08_space_filling example_09_cooling_channel
                         PROPERTIES LABELS slow TIMEOUT 600)
  endif()
endif()

if(CUTFLOW_BUILD_BENCHMARKS)
  add_executable(bench_foundation benchmarks/bench_foundation.cpp)
  target_link_libraries(bench_foundation PRIVATE cutflow)
  add_executable(bench_flow benchmarks/bench_flow.cpp)
  target_link_libraries(bench_flow PRIVATE cutflow)
  add_executable(bench_convergence benchmarks/bench_convergence.cpp)
  target_link_libraries(bench_convergence PRIVATE cutflow)
  add_executable(bench_flatten benchmarks/bench_flatten.cpp)
  target_link_libraries(bench_flatten PRIVATE cutflow)
  add_executable(bench_remesh benchmarks/bench_remesh.cpp)
  target_link_libraries(bench_remesh PRIVATE cutflow)
endif()

if(CUTFLOW_BUILD_FUZZERS)
  # The loader is self-contained: compile just its sources (the whole library takes far longer
  # to build instrumented). Keep in sync with the loader's files in add_library(cutflow ...).
  add_executable(fuzz_load_mesh test/fuzz/fuzz_load_mesh.cpp
    src/core/errors.cpp src/core/json_writer.cpp src/mesh/load_mesh.cpp
    src/mesh/read_polygon_soup.cpp src/mesh/read_obj.cpp src/mesh/read_off.cpp
    src/mesh/read_ply.cpp src/mesh/read_stl.cpp src/mesh/repair_soup.cpp src/mesh/mesh_report.cpp)
  target_compile_features(fuzz_load_mesh PRIVATE cxx_std_17)
  target_include_directories(fuzz_load_mesh PRIVATE ${PROJECT_SOURCE_DIR}/include)
  target_link_libraries(fuzz_load_mesh PRIVATE CGAL::CGAL Eigen3::Eigen Boost::iostreams ZLIB::ZLIB)
  target_link_options(fuzz_load_mesh PRIVATE -fsanitize=fuzzer)
endif()

include(GNUInstallDirs)
install(TARGETS cutflow EXPORT cutflowTargets)
install(DIRECTORY include/cutflow DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
if(CUTFLOW_BUILD_CLI)
  install(TARGETS cutflow_cli)
endif()
# The CMake package: find_package(cutflow) in a consumer, with the dependencies it needs.
include(CMakePackageConfigHelpers)
set(CUTFLOW_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/cutflow)
install(EXPORT cutflowTargets NAMESPACE cutflow:: DESTINATION ${CUTFLOW_CMAKE_DIR})
configure_package_config_file(cmake/cutflowConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/cutflowConfig.cmake INSTALL_DESTINATION ${CUTFLOW_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/cutflowConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/cutflowConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/cutflowConfigVersion.cmake
              cmake/FindCHOLMOD.cmake
        DESTINATION ${CUTFLOW_CMAKE_DIR})
# The Python module `cutflow` (pybind11) in build/python: PYTHONPATH=build/python python3.
option(CUTFLOW_BUILD_PYTHON "Build the Python module (needs pybind11)" ${CUTFLOW_TOPLEVEL})
if(CUTFLOW_BUILD_PYTHON AND NOT DEFINED Python_EXECUTABLE)
  # The first python3 on PATH that has numpy (a pyenv or conda python ahead of it may not).
  string(REPLACE ":" ";" cutflow_path "$ENV{PATH}")
  foreach(dir ${cutflow_path})
    if(EXISTS "${dir}/python3" AND NOT DEFINED Python_EXECUTABLE)
      execute_process(COMMAND "${dir}/python3" -c "import numpy" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
      if(rc EQUAL 0)
        set(Python_EXECUTABLE "${dir}/python3")
      endif()
    endif()
  endforeach()
endif()
if(CUTFLOW_BUILD_PYTHON)
  find_package(Python COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG)
endif()
if(CUTFLOW_BUILD_PYTHON AND pybind11_FOUND AND Python_FOUND)
  pybind11_add_module(cutflow_python src/python/cutflow_module.cpp)
  set_target_properties(cutflow_python PROPERTIES OUTPUT_NAME cutflow
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
  target_link_libraries(cutflow_python PRIVATE cutflow)
  install(TARGETS cutflow_python DESTINATION
          ${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages)
  if(CUTFLOW_BUILD_TESTS)
    add_test(NAME python_module COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
             ${PROJECT_SOURCE_DIR}/test/python)
    set_tests_properties(python_module PROPERTIES LABELS fast TIMEOUT 600
                         ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;CUTFLOW_CLI=$<TARGET_FILE:cutflow_cli>")
  endif()
elseif(CUTFLOW_BUILD_PYTHON)
  message(STATUS "cutflow: pybind11 or Python not found, no Python module")
endif()
# The API reference: `cmake --build build --target docs` (Doxygen, public headers and README)
# into build/docs/html. Any Doxygen warning fails the target, and the test below builds it.
find_package(Doxygen QUIET)
if(DOXYGEN_FOUND)
  set(DOXYGEN_PROJECT_NUMBER ${PROJECT_VERSION})
  set(DOXYGEN_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/docs)
  set(DOXYGEN_USE_MDFILE_AS_MAINPAGE ${PROJECT_SOURCE_DIR}/README.md)
  set(DOXYGEN_STRIP_FROM_PATH ${PROJECT_SOURCE_DIR}/include)
  set(DOXYGEN_STRIP_FROM_INC_PATH ${PROJECT_SOURCE_DIR}/include)
  set(DOXYGEN_INPUT_FILTER "sed -f ${PROJECT_SOURCE_DIR}/cmake/doxygen_filter.sed")
  set(DOXYGEN_WARN_IF_UNDOCUMENTED NO)     # terse internals are fine; wrong docs are not
  set(DOXYGEN_WARN_IF_INCOMPLETE_DOC NO)
  set(DOXYGEN_WARN_AS_ERROR FAIL_ON_WARNINGS)
  set(DOXYGEN_HAVE_DOT NO)
  set(DOXYGEN_QUIET YES)
  doxygen_add_docs(docs ${PROJECT_SOURCE_DIR}/include/cutflow ${PROJECT_SOURCE_DIR}/README.md
                   COMMENT "API reference in ${CMAKE_BINARY_DIR}/docs/html")
  if(CUTFLOW_BUILD_TESTS)
    add_test(NAME api_reference_builds_without_warnings
             COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target docs)
    set_tests_properties(api_reference_builds_without_warnings PROPERTIES LABELS fast TIMEOUT 300)
  endif()
endif()
if(CUTFLOW_BUILD_TESTS)
  # Installs into a temporary prefix and builds test/consumer against it (about a minute).
  add_test(NAME installed_package_builds_a_consumer
           COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR}
                   -DWORK=${CMAKE_BINARY_DIR}/consumer_check
                   -DSOURCE=${PROJECT_SOURCE_DIR}/test/consumer
                   -DMESH=${PROJECT_SOURCE_DIR}/examples/data/spot.obj
                   -P ${PROJECT_SOURCE_DIR}/cmake/test_consumer.cmake)
  set_tests_properties(installed_package_builds_a_consumer PROPERTIES LABELS slow TIMEOUT 900)
endif()
