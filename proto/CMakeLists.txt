# SPDX-License-Identifier: Apache-2.0
# meshadapt_proto: the generated protobuf and gRPC code of meshadapt.v1, and nothing else (it gets none of
# our warning flags). meshadapt_wire: the mesh chunking and checksum both ends of the wire share.
set(MESHADAPT_PROTO_SRC ${CMAKE_CURRENT_SOURCE_DIR}/meshadapt/v1/meshadapt.proto)
set(MESHADAPT_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(MESHADAPT_PROTO_GEN
  ${MESHADAPT_PROTO_OUT}/meshadapt/v1/meshadapt.pb.cc
  ${MESHADAPT_PROTO_OUT}/meshadapt/v1/meshadapt.pb.h
  ${MESHADAPT_PROTO_OUT}/meshadapt/v1/meshadapt.grpc.pb.cc
  ${MESHADAPT_PROTO_OUT}/meshadapt/v1/meshadapt.grpc.pb.h
)
add_custom_command(
  OUTPUT ${MESHADAPT_PROTO_GEN}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${MESHADAPT_PROTO_OUT}
  COMMAND protobuf::protoc
    --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
    --cpp_out=${MESHADAPT_PROTO_OUT}
    --grpc_out=${MESHADAPT_PROTO_OUT}
    --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
    ${MESHADAPT_PROTO_SRC}
  DEPENDS ${MESHADAPT_PROTO_SRC} protobuf::protoc gRPC::grpc_cpp_plugin
  COMMENT "protoc: meshadapt/v1/meshadapt.proto"
  VERBATIM
)
add_library(meshadapt_proto STATIC ${MESHADAPT_PROTO_GEN})
# SYSTEM: generated headers must not trip our warnings in the files that include them.
target_include_directories(meshadapt_proto SYSTEM PUBLIC ${MESHADAPT_PROTO_OUT})
target_link_libraries(meshadapt_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
set_target_properties(meshadapt_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(meshadapt_wire STATIC wire/mesh_wire.cc wire/refine_wire.cc)
target_include_directories(meshadapt_wire PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(meshadapt_wire PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt_wire PUBLIC meshadapt_proto meshadapt_core PRIVATE OpenSSL::Crypto)

add_library(meshadapt_tls_files STATIC tls/pem_files.cc)
target_include_directories(meshadapt_tls_files PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(meshadapt_tls_files PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt_tls_files PUBLIC absl::status absl::statusor absl::strings PRIVATE OpenSSL::Crypto)
