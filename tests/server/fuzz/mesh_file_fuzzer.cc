// SPDX-License-Identifier: Apache-2.0
// libFuzzer target: mesh file parsing (io::ParseMeshFile: every reader the content selects, the Gmsh MSH
// 4.0 path and, through a scratch file, CGNS / Exodus), then validation of what parsed. Seeds (written where
// MESHADAPT_FUZZ_SEEDS points): a quad grid as MSH 4.0 ASCII (with $NodeData) and binary, MSH 4.1 ASCII, and CGNS.
// deploy/run-fuzz.sh SECONDS mesh_file_fuzzer builds and runs it.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "core/io/mesh_file.h"
#include "core/validate.h"
#include "tests/testing/mesh_builders.h"

namespace {

template <typename T>
void Put(std::string* s, T v) {
  s->append(reinterpret_cast<const char*>(&v), sizeof(T));
}

// MSH 4.0 of a 2 x 1 quad grid with one entity of physical 4.
std::string Msh40(bool binary) {
  if (!binary) {
    return "$MeshFormat\n4 0 8\n$EndMeshFormat\n$Entities\n0 0 1 0\n1 0 0 0 2 1 0 1 4 0\n$EndEntities\n"
           "$Nodes\n1 6\n1 2 0 6\n1 0 0 0\n2 1 0 0\n3 2 0 0\n4 0 1 0\n5 1 1 0\n6 2 1 0\n$EndNodes\n"
           "$Elements\n1 2\n1 2 3 2\n1 1 2 5 4\n2 2 3 6 5\n$EndElements\n"
           "$NodeData\n1\n\"target_size\"\n1\n0\n3\n0\n1\n2\n1 0.5\n2 0.5\n$EndNodeData\n";
  }
  std::string s = "$MeshFormat\n4 1 8\n";
  Put<int32_t>(&s, 1);
  s += "\n$EndMeshFormat\n$Nodes\n";
  Put<uint64_t>(&s, 1);
  Put<uint64_t>(&s, 6);
  for (int32_t v : {1, 2, 0}) Put<int32_t>(&s, v);
  Put<uint64_t>(&s, 6);
  for (int i = 0; i < 6; ++i) {
    Put<int32_t>(&s, i + 1);
    Put<double>(&s, i % 3);
    Put<double>(&s, i / 3);
    Put<double>(&s, 0);
  }
  s += "\n$EndNodes\n$Elements\n";
  Put<uint64_t>(&s, 1);
  Put<uint64_t>(&s, 2);
  for (int32_t v : {1, 2, 3}) Put<int32_t>(&s, v);
  Put<uint64_t>(&s, 2);
  for (int32_t v : {1, 1, 2, 5, 4, 2, 2, 3, 6, 5}) Put<int32_t>(&s, v);
  return s + "\n$EndElements\n";
}

void WriteSeeds(const std::string& dir) {
  using meshadapt::io::FileFormat;
  meshadapt::io::MeshFile file;
  file.mesh = meshadapt::testing::QuadGrid(3, 2);
  meshadapt::io::WriteOptions ascii;
  ascii.encoding = meshadapt::io::Encoding::kAscii;
  const std::string seeds[] = {
      Msh40(false), Msh40(true),
      meshadapt::io::FormatMeshFile(file, FileFormat::kGmsh, ascii).value_or(""),
      meshadapt::io::FormatMeshFile(file, FileFormat::kCgns, {}).value_or(""),
  };
  int index = 0;
  for (const std::string& bytes : seeds) {
    std::ofstream(dir + "/seed" + std::to_string(index++), std::ios::binary) << bytes;
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* dir = std::getenv("MESHADAPT_FUZZ_SEEDS")) WriteSeeds(dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  // The last byte's parity picks the default options or `coarsen --transfer`'s (every array, vectors and
  // time steps kept), so both paths of the data-array parsers are fuzzed.
  meshadapt::io::ReadOptions options;
  if (size > 0 && data[size - 1] % 2 == 1) {
    options.all_data_arrays = true;
    options.vector_arrays = true;
    options.all_time_steps = true;
  }
  absl::StatusOr<meshadapt::io::MeshFile> file = meshadapt::io::ParseMeshFile(bytes, "fuzz", options);
  if (file.ok()) {
    meshadapt::core::ValidationReport report;
    (void)meshadapt::core::Validate(&file->mesh, &report);
  }
  return 0;
}
