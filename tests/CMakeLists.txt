# Tests (GoogleTest via ctest) and benchmarks (target `bench`).
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(meshadapt_testing STATIC
  testing/coarsen_checks.cc
  testing/mesh_builders.cc
)
target_include_directories(meshadapt_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(meshadapt_testing PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt_testing PUBLIC meshadapt_core GTest::gmock)

if(MESHADAPT_BUILD_TESTS)
  add_executable(core_tests
    core/adjacency_test.cc
    core/coarsen_test.cc
    core/csr_test.cc
    core/hex_dual_test.cc
    core/pillow_test.cc
    core/property_test.cc
    core/quad_dual_test.cc
    core/quality_test.cc
    core/reference_cell_test.cc
    core/region_test.cc
    core/smooth_test.cc
    core/validate_test.cc
  )
  target_compile_options(core_tests PRIVATE ${MESHADAPT_WARNINGS})
  target_compile_definitions(core_tests PRIVATE MESHADAPT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  target_link_libraries(core_tests PRIVATE meshadapt_testing meshadapt_io GTest::gmock_main)
  gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)

  add_executable(io_tests
    io/gmsh_test.cc
    io/io_util_test.cc
    io/mesh_file_test.cc
    io/vtk_legacy_test.cc
    io/vtu_test.cc
  )
  target_compile_options(io_tests PRIVATE ${MESHADAPT_WARNINGS})
  target_compile_definitions(io_tests PRIVATE MESHADAPT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  target_link_libraries(io_tests PRIVATE meshadapt_io meshadapt_testing GTest::gmock_main)
  gtest_discover_tests(io_tests DISCOVERY_TIMEOUT 60)

  add_executable(cli_tests cli/cli_test.cc)
  target_compile_options(cli_tests PRIVATE ${MESHADAPT_WARNINGS})
  target_compile_definitions(cli_tests PRIVATE
    MESHADAPT_CLI="$<TARGET_FILE:meshadapt>"
    MESHADAPT_EXAMPLES="${PROJECT_SOURCE_DIR}/deploy/examples")
  target_link_libraries(cli_tests PRIVATE meshadapt_io meshadapt_testing nlohmann_json::nlohmann_json GTest::gmock_main)
  add_dependencies(cli_tests meshadapt)
  gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60)
  add_subdirectory(server)
endif()

if(MESHADAPT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(bench bench/foundation_bench.cc)
  set_target_properties(bench PROPERTIES OUTPUT_NAME meshadapt_bench)
  target_compile_options(bench PRIVATE ${MESHADAPT_WARNINGS})
  target_link_libraries(bench PRIVATE meshadapt_io meshadapt_testing benchmark::benchmark)

  add_executable(coarsen_bench bench/coarsen_bench.cc)
  set_target_properties(coarsen_bench PROPERTIES OUTPUT_NAME meshadapt_coarsen_bench)
  target_compile_options(coarsen_bench PRIVATE ${MESHADAPT_WARNINGS})
  target_compile_definitions(coarsen_bench PRIVATE MESHADAPT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  target_link_libraries(coarsen_bench PRIVATE meshadapt_io meshadapt_testing benchmark::benchmark)
endif()
