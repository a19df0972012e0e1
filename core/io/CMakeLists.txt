# meshadapt_io: file readers and writers; depends on meshadapt_core only (plus zlib for compressed VTU and
# libexodusii for Exodus II, libcgns for CGNS).
add_library(meshadapt_io
  abaqus.cc
  assemble.cc
  cgns.cc
  exodus.cc
  gmsh_reader.cc
  gmsh_writer.cc
  io_util.cc
  medit.cc
  mesh_file.cc
  mfem.cc
  text_mesh.cc
  vtk_common.cc
  vtk_legacy.cc
  vtu.cc
)
target_compile_options(meshadapt_io PRIVATE ${MESHADAPT_WARNINGS})
# Exodus II: Debian's libexodusii-dev (it brings netCDF).
find_path(EXODUSII_INCLUDE_DIR exodusII.h REQUIRED)
find_library(EXODUSII_LIBRARY NAMES exoIIv2c exodus REQUIRED)
target_include_directories(meshadapt_io SYSTEM PRIVATE ${EXODUSII_INCLUDE_DIR})
target_link_libraries(meshadapt_io PUBLIC meshadapt_core PRIVATE ZLIB::ZLIB ${EXODUSII_LIBRARY})
# CGNS: Debian's libcgns-dev (3.4, HDF5 backend).
find_path(CGNS_INCLUDE_DIR cgnslib.h REQUIRED)
find_library(CGNS_LIBRARY NAMES cgns REQUIRED)
target_include_directories(meshadapt_io SYSTEM PRIVATE ${CGNS_INCLUDE_DIR})
target_link_libraries(meshadapt_io PRIVATE ${CGNS_LIBRARY})
