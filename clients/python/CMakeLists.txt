# SPDX-License-Identifier: Apache-2.0
# Python client stubs: protoc with Debian's grpc_python_plugin (protobuf-compiler-grpc) writes
# meshadapt/v1/meshadapt_pb2{,_grpc}.py into <build>/clients/python/gen, where meshadapt_client looks for them.
find_program(MESHADAPT_GRPC_PYTHON_PLUGIN grpc_python_plugin)
set(MESHADAPT_PYTHON_STUBS_DIR ${CMAKE_CURRENT_BINARY_DIR}/gen CACHE INTERNAL "generated meshadapt.v1 Python stubs")
if(NOT MESHADAPT_GRPC_PYTHON_PLUGIN)
  message(STATUS "grpc_python_plugin not found: no Python client stubs (the Python client tests are skipped)")
  return()
endif()
set(MESHADAPT_PYTHON_STUBS
  ${MESHADAPT_PYTHON_STUBS_DIR}/meshadapt/v1/meshadapt_pb2.py
  ${MESHADAPT_PYTHON_STUBS_DIR}/meshadapt/v1/meshadapt_pb2_grpc.py)
add_custom_command(
  OUTPUT ${MESHADAPT_PYTHON_STUBS}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MESHADAPT_PYTHON_STUBS_DIR}
  COMMAND protobuf::protoc
    --proto_path=${PROJECT_SOURCE_DIR}/proto
    --python_out=${MESHADAPT_PYTHON_STUBS_DIR}
    --grpc_python_out=${MESHADAPT_PYTHON_STUBS_DIR}
    --plugin=protoc-gen-grpc_python=${MESHADAPT_GRPC_PYTHON_PLUGIN}
    ${PROJECT_SOURCE_DIR}/proto/meshadapt/v1/meshadapt.proto
  DEPENDS ${PROJECT_SOURCE_DIR}/proto/meshadapt/v1/meshadapt.proto protobuf::protoc
  COMMENT "protoc: meshadapt/v1/meshadapt.proto (Python stubs)"
  VERBATIM
)
add_custom_target(python_client_stubs ALL DEPENDS ${MESHADAPT_PYTHON_STUBS})
