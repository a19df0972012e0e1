# SPDX-License-Identifier: Apache-2.0
# Server tests: in-process servers on 127.0.0.1:0, the meshadapt-server binary as a child process, and the
# buf lint check of the API.

# Client stubs of server reflection (generated code: no warning flags); the health stub is the client's
# (clients/protos, meshadapt_health_proto).
set(SERVER_TEST_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR}/protos)
set(SERVER_TEST_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(SERVER_TEST_PROTOS meshadapt_testing/reflection)
set(SERVER_TEST_PROTO_GEN)
foreach(proto ${SERVER_TEST_PROTOS})
  list(APPEND SERVER_TEST_PROTO_GEN
    ${SERVER_TEST_PROTO_OUT}/${proto}.pb.cc ${SERVER_TEST_PROTO_OUT}/${proto}.grpc.pb.cc)
  set(SERVER_TEST_PROTO_FILES ${SERVER_TEST_PROTO_FILES} ${SERVER_TEST_PROTO_DIR}/${proto}.proto)
endforeach()
add_custom_command(
  OUTPUT ${SERVER_TEST_PROTO_GEN}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${SERVER_TEST_PROTO_OUT}
  COMMAND protobuf::protoc --proto_path=${SERVER_TEST_PROTO_DIR} --cpp_out=${SERVER_TEST_PROTO_OUT}
    --grpc_out=${SERVER_TEST_PROTO_OUT} --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
    ${SERVER_TEST_PROTO_FILES}
  DEPENDS ${SERVER_TEST_PROTO_FILES} protobuf::protoc gRPC::grpc_cpp_plugin
  COMMENT "protoc: test stubs for server reflection"
  VERBATIM
)
add_library(server_test_protos STATIC ${SERVER_TEST_PROTO_GEN})
target_include_directories(server_test_protos SYSTEM PUBLIC ${SERVER_TEST_PROTO_OUT})
target_link_libraries(server_test_protos PUBLIC meshadapt_health_proto protobuf::libprotobuf gRPC::grpc++)

add_executable(server_tests
  connection_age_test.cc
  drain_test.cc
  metrics_test.cc
  process_test.cc
  region_only_test.cc
  refine_service_test.cc
  service_test.cc
  size_field_service_test.cc
  status_convert_test.cc
  test_util.cc
  tls_test.cc
  wire_test.cc
  worker_pool_test.cc
)
target_compile_options(server_tests PRIVATE ${MESHADAPT_WARNINGS})
target_compile_definitions(server_tests PRIVATE
  MESHADAPT_SERVER_BIN="$<TARGET_FILE:meshadapt-server>"
  MESHADAPT_CLI="$<TARGET_FILE:meshadapt>"
  MESHADAPT_EXAMPLES="${PROJECT_SOURCE_DIR}/deploy/examples")
target_link_libraries(server_tests PRIVATE
  meshadapt_server_lib meshadapt_client meshadapt_testing server_test_protos nlohmann_json::nlohmann_json
  GTest::gmock_main)
add_dependencies(server_tests meshadapt-server meshadapt)
gtest_discover_tests(server_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The API passes `buf lint` (default rules, proto/buf.yaml); skipped where buf is not installed.
add_test(NAME proto_buf_lint COMMAND bash ${PROJECT_SOURCE_DIR}/proto/lint.sh)
set_tests_properties(proto_buf_lint PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)

# Round-trip benchmark (dry_run vs coarsening, 10k / 100k / 1M cells): build/bin/meshadapt_server_bench.
if(MESHADAPT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_executable(server_bench service_bench.cc)
  set_target_properties(server_bench PROPERTIES OUTPUT_NAME meshadapt_server_bench)
  target_compile_options(server_bench PRIVATE ${MESHADAPT_WARNINGS})
  target_link_libraries(server_bench PRIVATE meshadapt_server_lib meshadapt_client meshadapt_testing
                        benchmark::benchmark)
endif()

# libFuzzer target on request decoding and mesh validation (clang only; deploy/run-fuzz.sh).
option(MESHADAPT_FUZZ "Build the libFuzzer targets request_fuzzer and mesh_file_fuzzer (clang)" OFF)
if(MESHADAPT_FUZZ)
  add_executable(request_fuzzer fuzz/request_fuzzer.cc)
  target_compile_options(request_fuzzer PRIVATE ${MESHADAPT_WARNINGS} -fsanitize=fuzzer,address,undefined)
  target_link_options(request_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(request_fuzzer PRIVATE meshadapt_server_lib meshadapt_testing)
  # Mesh file readers (MSH 2.2 / 4.0 / 4.1, VTK, VTU, Exodus and CGNS through a scratch file).
  add_executable(mesh_file_fuzzer fuzz/mesh_file_fuzzer.cc)
  target_compile_options(mesh_file_fuzzer PRIVATE ${MESHADAPT_WARNINGS} -fsanitize=fuzzer,address,undefined)
  target_link_options(mesh_file_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(mesh_file_fuzzer PRIVATE meshadapt_io meshadapt_testing)
  # The MFEM, MEDIT and Abaqus readers, one target each.
  set(readers mfem medit abaqus)
  foreach(reader ${readers})
    list(FIND readers ${reader} index)
    math(EXPR index "${index} + 1")
    add_executable(${reader}_fuzzer fuzz/mesh_reader_fuzzer.cc)
    target_compile_definitions(${reader}_fuzzer PRIVATE MESHADAPT_FUZZ_READER=${index})
    target_compile_options(${reader}_fuzzer PRIVATE ${MESHADAPT_WARNINGS} -fsanitize=fuzzer,address,undefined)
    target_link_options(${reader}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${reader}_fuzzer PRIVATE meshadapt_io meshadapt_testing)
  endforeach()
endif()
