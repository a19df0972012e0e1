# meshadapt_io: file readers and writers; depends on meshadapt_core only (plus zlib for compressed VTU).
add_library(meshadapt_io
  assemble.cc
  gmsh_reader.cc
  gmsh_writer.cc
  io_util.cc
  mesh_file.cc
  vtk_common.cc
  vtk_legacy.cc
  vtu.cc
)
target_compile_options(meshadapt_io PRIVATE ${MESHADAPT_WARNINGS})
target_link_libraries(meshadapt_io PUBLIC meshadapt_core PRIVATE ZLIB::ZLIB)
