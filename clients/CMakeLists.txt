# SPDX-License-Identifier: Apache-2.0
# meshadapt_client: the C++ client of the gRPC service (absl::StatusOr API over meshadapt.v1).
add_library(meshadapt_client STATIC coarsen_client.cc)
target_include_directories(meshadapt_client PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(meshadapt_client PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt_client PUBLIC meshadapt_core meshadapt_wire gRPC::grpc++)

# Command-line client `meshadapt`: runs the core in-process, or through the service with --server.
add_executable(meshadapt
  cli/commands.cc
  cli/meshadapt_main.cc
)
target_compile_options(meshadapt PRIVATE ${MESHADAPT_WARNINGS})
target_include_directories(meshadapt PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(meshadapt PRIVATE meshadapt_io meshadapt_client CLI11::CLI11 nlohmann_json::nlohmann_json)
