# meshadapt_core: the mesh model and algorithms; pure C++20 + Abseil (no gRPC, protobuf or logging).
add_library(meshadapt_core
  adapt.cc
  adjacency.cc
  boundary_model.cc
  coarsen.cc
  coincident.cc
  field_transfer.cc
  csr.cc
  grid.cc
  hex_doublet.cc
  hex_dual.cc
  hex_pass.cc
  level_progress.cc
  mesh.cc
  mesh_sets.cc
  orient.cc
  pass_common.cc
  parallel.cc
  pillow.cc
  provenance.cc
  quad_dual.cc
  quad_method_choice.cc
  quad_pass.cc
  quad_simplify.cc
  quality.cc
  refine.cc
  refine_hex.cc
  refine_quad.cc
  region.cc
  set_transfer.cc
  size_coarsen.cc
  size_field.cc
  smooth.cc
  region_piece.cc
  submesh.cc
  validate.cc
)
target_include_directories(meshadapt_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(meshadapt_core PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt_core PUBLIC Threads::Threads absl::status absl::statusor absl::strings absl::str_format
                      absl::span absl::flat_hash_map)

add_subdirectory(io)
