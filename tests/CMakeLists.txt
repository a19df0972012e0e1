# Tests (GoogleTest via ctest) and benchmarks (target `bench`).
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(meshadapt_testing STATIC
  testing/coarsen_checks.cc
  testing/gmsh_meshes.cc
  testing/mesh_builders.cc
  testing/set_checks.cc
  testing/shell.cc
  testing/size_checks.cc
)
target_include_directories(meshadapt_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(meshadapt_testing PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt_testing PUBLIC meshadapt_core meshadapt_io GTest::gmock)

if(MESHADAPT_BUILD_TESTS)
  add_executable(core_tests
    core/adapt_test.cc
    core/adjacency_test.cc
    core/boundary_model_test.cc
    core/coarsen_test.cc
    core/region_piece_test.cc
    core/parallel_test.cc
    core/curved_coarsen_test.cc
    core/field_transfer_test.cc
    core/csr_test.cc
    core/hex_coarsen_test.cc
    core/hex_doublet_test.cc
    core/hex_dual_test.cc
    core/hex_region_test.cc
    core/region_property_test.cc
    core/mesh_sets_test.cc
    core/pillow_test.cc
    core/property_test.cc
    core/quad_dual_test.cc
    core/quad_method_choice_test.cc
    core/quad_simplify_test.cc
    core/quality_test.cc
    core/refine_test.cc
    core/reference_cell_test.cc
    core/refine_hex_test.cc
    core/seam_test.cc
    core/region_test.cc
    core/size_field_test.cc
    core/size_fit_report_test.cc
    core/size_fit_test.cc
    core/smooth_test.cc
    core/validate_test.cc
  )
  target_compile_options(core_tests PRIVATE ${MESHADAPT_WARNINGS})
  target_compile_definitions(core_tests PRIVATE MESHADAPT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  target_link_libraries(core_tests PRIVATE meshadapt_testing meshadapt_io GTest::gmock_main)
  gtest_discover_tests(core_tests DISCOVERY_TIMEOUT 60)

  add_executable(io_tests
    io/cgns_test.cc
    io/exodus_test.cc
    io/fem_formats_test.cc
    io/gmsh_test.cc
    io/io_util_test.cc
    io/mesh_file_test.cc
    io/msh40_data_test.cc
    io/vtk_legacy_test.cc
    io/vtu_test.cc
  )
  target_compile_options(io_tests PRIVATE ${MESHADAPT_WARNINGS})
  target_compile_definitions(io_tests PRIVATE MESHADAPT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                               MESHADAPT_EXAMPLES="${PROJECT_SOURCE_DIR}/deploy/examples")
  # cgns_test / msh40_data_test write the files meshadapt refuses or reads with libcgns / libexodusii itself.
  target_include_directories(io_tests SYSTEM PRIVATE ${CGNS_INCLUDE_DIR} ${EXODUSII_INCLUDE_DIR})
  target_link_libraries(io_tests PRIVATE meshadapt_io meshadapt_testing GTest::gmock_main ${CGNS_LIBRARY}
                                         ${EXODUSII_LIBRARY})
  gtest_discover_tests(io_tests DISCOVERY_TIMEOUT 60)

  add_executable(cli_tests cli/cli_test.cc cli/refine_test.cc cli/render_test.cc)
  target_compile_options(cli_tests PRIVATE ${MESHADAPT_WARNINGS})
  target_compile_definitions(cli_tests PRIVATE
    MESHADAPT_CLI="$<TARGET_FILE:meshadapt>"
    MESHADAPT_EXAMPLES="${PROJECT_SOURCE_DIR}/deploy/examples"
    MESHADAPT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data")
  target_link_libraries(cli_tests PRIVATE meshadapt_io meshadapt_testing meshadapt_render nlohmann_json::nlohmann_json
                        GTest::gmock_main)
  add_dependencies(cli_tests meshadapt)
  gtest_discover_tests(cli_tests DISCOVERY_TIMEOUT 60)
  # Exodus files we write open in VTK's (ParaView's) vtkExodusIIReader with the report's counts.
  add_test(NAME exodus_vtk_reader
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/io/exodus_vtk_check.py $<TARGET_FILE:meshadapt>
                   ${PROJECT_SOURCE_DIR}/deploy/examples ${CMAKE_CURRENT_BINARY_DIR}/exodus_vtk_check)
  set_tests_properties(exodus_vtk_reader PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  # CGNS files we write open in VTK's vtkCGNSReader with the counts `meshadapt info` gives.
  add_test(NAME cgns_vtk_reader
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/io/cgns_vtk_check.py $<TARGET_FILE:meshadapt>
                   ${PROJECT_SOURCE_DIR}/deploy/examples ${CMAKE_CURRENT_BINARY_DIR}/cgns_vtk_check)
  set_tests_properties(cgns_vtk_reader PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  add_subdirectory(server)
  add_subdirectory(deploy)
  add_subdirectory(docs)

  # `meshadapt health`, the progress bar and meshadapt-load against in-process servers (the load tool and
  # the CLI run as child processes).
  add_executable(tools_tests tools/tools_test.cc server/test_util.cc ${PROJECT_SOURCE_DIR}/clients/load/go_duration.cc)
  target_compile_options(tools_tests PRIVATE ${MESHADAPT_WARNINGS})
  target_compile_definitions(tools_tests PRIVATE
    MESHADAPT_CLI="$<TARGET_FILE:meshadapt>"
    MESHADAPT_LOAD="$<TARGET_FILE:meshadapt-load>")
  target_link_libraries(tools_tests PRIVATE meshadapt_server_lib meshadapt_client meshadapt_io meshadapt_testing
                        server_test_protos nlohmann_json::nlohmann_json GTest::gmock_main)
  add_dependencies(tools_tests meshadapt meshadapt-load)
  gtest_discover_tests(tools_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)
  add_subdirectory(clients)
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

  add_executable(refine_bench bench/refine_bench.cc)
  set_target_properties(refine_bench PROPERTIES OUTPUT_NAME meshadapt_refine_bench)
  target_compile_options(refine_bench PRIVATE ${MESHADAPT_WARNINGS})
  target_link_libraries(refine_bench PRIVATE meshadapt_io meshadapt_testing benchmark::benchmark)
endif()
