# SPDX-License-Identifier: Apache-2.0
# meshadapt_server_lib: the service (transport, pool, limits, metrics, logs) over meshadapt_core;
# meshadapt-server: the executable (build/bin/meshadapt-server).
add_library(meshadapt_server_lib STATIC
  coarsen_job.cc
  coarsen_service.cc
  logging.cc
  metrics.cc
  proto_convert.cc
  server.cc
  status_convert.cc
  worker_pool.cc
)
target_include_directories(meshadapt_server_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(meshadapt_server_lib PRIVATE ${MESHADAPT_WARNINGS})
target_compile_definitions(meshadapt_server_lib PUBLIC MESHADAPT_VERSION="${PROJECT_VERSION}")
target_link_libraries(meshadapt_server_lib
  PUBLIC meshadapt_core meshadapt_wire meshadapt_proto meshadapt_health_proto gRPC::grpc++ prometheus-cpp::core
         prometheus-cpp::pull spdlog::spdlog
  PRIVATE meshadapt_tls_files gRPC::grpc++_reflection nlohmann_json::nlohmann_json Threads::Threads)

add_executable(meshadapt-server main.cc)
target_compile_options(meshadapt-server PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt-server PRIVATE meshadapt_server_lib CLI11::CLI11)
