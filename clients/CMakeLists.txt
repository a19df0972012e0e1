# SPDX-License-Identifier: Apache-2.0
# meshadapt_client: the C++ client of the gRPC service (absl::StatusOr API over meshadapt.v1).
add_library(meshadapt_client STATIC coarsen_client.cc)
target_include_directories(meshadapt_client PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(meshadapt_client PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt_client PUBLIC meshadapt_core meshadapt_wire gRPC::grpc++ PRIVATE meshadapt_tls_files)

# meshadapt_health_client: grpc.health.v1 Check (`meshadapt health`). Its generated stub
# (meshadapt_health_proto, also used by tests/server) is kept out of meshadapt_client: a program links one copy.
set(MESHADAPT_HEALTH_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/protos/grpc/health/v1/health.proto)
set(MESHADAPT_HEALTH_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(MESHADAPT_HEALTH_GEN
  ${MESHADAPT_HEALTH_OUT}/grpc/health/v1/health.pb.cc ${MESHADAPT_HEALTH_OUT}/grpc/health/v1/health.pb.h
  ${MESHADAPT_HEALTH_OUT}/grpc/health/v1/health.grpc.pb.cc ${MESHADAPT_HEALTH_OUT}/grpc/health/v1/health.grpc.pb.h)
add_custom_command(
  OUTPUT ${MESHADAPT_HEALTH_GEN}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MESHADAPT_HEALTH_OUT}
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR}/protos --cpp_out=${MESHADAPT_HEALTH_OUT}
    --grpc_out=${MESHADAPT_HEALTH_OUT} --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
    ${MESHADAPT_HEALTH_PROTO}
  DEPENDS ${MESHADAPT_HEALTH_PROTO} protobuf::protoc gRPC::grpc_cpp_plugin
  COMMENT "protoc: grpc/health/v1/health.proto (client stub)"
  VERBATIM
)
add_library(meshadapt_health_proto STATIC ${MESHADAPT_HEALTH_GEN})
target_include_directories(meshadapt_health_proto SYSTEM PUBLIC ${MESHADAPT_HEALTH_OUT})
target_link_libraries(meshadapt_health_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
add_library(meshadapt_health_client STATIC health_client.cc)
target_compile_options(meshadapt_health_client PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt_health_client PUBLIC meshadapt_client PRIVATE meshadapt_health_proto)

# meshadapt_render: pictures of meshes and the quality histogram with cairo (`meshadapt render`,
# `coarsen --report-plot`); kept out of core/, which is C++20 + Abseil only.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
add_library(meshadapt_render STATIC
  cli/render/color_map.cc
  cli/render/faces.cc
  cli/render/histogram_plot.cc
  cli/render/picture.cc
  cli/render/surface.cc
  cli/render/view.cc
)
target_include_directories(meshadapt_render PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(meshadapt_render PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt_render PUBLIC meshadapt_core PkgConfig::CAIRO)

# Command-line client `meshadapt`: runs the core in-process, or through the service with --server.
add_executable(meshadapt
  cli/commands.cc
  cli/meshadapt_main.cc
  cli/refine_command.cc
  cli/refine_remote.cc
  cli/render_command.cc
)
target_compile_options(meshadapt PRIVATE ${MESHADAPT_WARNINGS})
target_include_directories(meshadapt PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(meshadapt PRIVATE meshadapt_io meshadapt_client meshadapt_health_client meshadapt_render CLI11::CLI11
                      nlohmann_json::nlohmann_json)

# Load generator `meshadapt-load` (ghz-style report; docs/performance.md "Load testing").
add_executable(meshadapt-load load/load_main.cc load/load_runner.cc load/load_report.cc load/load_html.cc
               load/go_duration.cc)
target_compile_options(meshadapt-load PRIVATE ${MESHADAPT_WARNINGS})
target_include_directories(meshadapt-load PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(meshadapt-load PRIVATE meshadapt_io meshadapt_client CLI11::CLI11 nlohmann_json::nlohmann_json
                      Threads::Threads)

# Python client stubs (clients/python; the Node.js client in clients/node needs no build step).
add_subdirectory(python)
