# SPDX-License-Identifier: Apache-2.0
cmake_minimum_required(VERSION 3.25)
project(meshadapt VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MESHADAPT_WERROR "Treat warnings in our code as errors" OFF)
option(MESHADAPT_BUILD_TESTS "Build tests" ON)
option(MESHADAPT_BUILD_BENCH "Build benchmarks (target bench)" ON)

# Warnings apply to our targets only (added per target), never to third-party headers.
set(MESHADAPT_WARNINGS -Wall -Wextra -Wpedantic)
if(MESHADAPT_WERROR)
  list(APPEND MESHADAPT_WARNINGS -Werror)
endif()

find_package(absl REQUIRED)
find_package(ZLIB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_subdirectory(core)
add_subdirectory(clients)
if(MESHADAPT_BUILD_TESTS OR MESHADAPT_BUILD_BENCH)
  enable_testing()
  add_subdirectory(tests)
endif()
