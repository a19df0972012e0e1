# Command-line client `meshadapt` (runs the core in-process; the gRPC client joins it with the service).
add_executable(meshadapt
  cli/commands.cc
  cli/meshadapt_main.cc
)
target_compile_options(meshadapt PRIVATE ${MESHADAPT_WARNINGS})
target_include_directories(meshadapt PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(meshadapt PRIVATE meshadapt_io CLI11::CLI11 nlohmann_json::nlohmann_json)
