// SPDX-License-Identifier: Apache-2.0
// libFuzzer targets for the text mesh readers: mfem_fuzzer, medit_fuzzer and abaqus_fuzzer are this file
// built with MESHADAPT_FUZZ_READER = 1, 2 or 3. Input: the bytes of a file. What parses is validated,
// written back in the same format, and that output must parse again to the same nodes and cells.
// deploy/run-fuzz.sh SECONDS TARGET builds and runs one.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <string>

#include "absl/strings/string_view.h"
#include "core/io/abaqus.h"
#include "core/io/medit.h"
#include "core/io/mesh_file.h"
#include "core/io/mfem.h"
#include "core/mesh_sets.h"
#include "core/validate.h"
#include "tests/testing/mesh_builders.h"

namespace {

using meshadapt::io::FileFormat;
using meshadapt::io::MeshFile;

#if MESHADAPT_FUZZ_READER == 1
constexpr FileFormat kFormat = FileFormat::kMfem;
absl::StatusOr<MeshFile> Parse(absl::string_view b) { return meshadapt::io::ParseMfem(b, "fuzz.mesh"); }
#elif MESHADAPT_FUZZ_READER == 2
constexpr FileFormat kFormat = FileFormat::kMedit;
absl::StatusOr<MeshFile> Parse(absl::string_view b) { return meshadapt::io::ParseMedit(b, "fuzz.mesh"); }
#else
constexpr FileFormat kFormat = FileFormat::kAbaqus;
absl::StatusOr<MeshFile> Parse(absl::string_view b) { return meshadapt::io::ParseAbaqus(b, "fuzz.inp"); }
#endif

// Seeds: a small quad and hex mesh with two blocks, a side set and a node set, in this reader's format
// (MFEM also as INLINE).
void WriteSeeds(const std::string& dir) {
  int index = 0;
  for (bool hex : {false, true}) {
    MeshFile f;
    f.mesh = hex ? meshadapt::testing::HexGrid(2, 2, 1) : meshadapt::testing::QuadGrid(3, 2);
    meshadapt::testing::SplitBlocks(&f.mesh, 1.0, 1, 2);
    meshadapt::core::SideSet& s = f.sets.side_sets.emplace_back();
    s.id = 4;
    s.name = "bottom";
    s.cells = {0, 1};
    s.local_facets = {0, 0};
    meshadapt::core::NodeSet& n = f.sets.node_sets.emplace_back();
    n.id = 2;
    n.nodes = {0, 3};
    const absl::StatusOr<std::string> bytes = meshadapt::io::FormatMeshFile(f, kFormat, {});
    if (bytes.ok()) std::ofstream(dir + "/seed" + std::to_string(index++), std::ios::binary) << *bytes;
  }
  if (kFormat == FileFormat::kMfem) {
    std::ofstream(dir + "/seed_inline", std::ios::binary) << "MFEM INLINE mesh v1.0\ntype = hex\nnx = 2\nny = 2\nnz = 3\nsz = 2\n";
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* /*argc*/, char*** /*argv*/) {
  if (const char* dir = std::getenv("MESHADAPT_FUZZ_SEEDS")) WriteSeeds(dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const absl::string_view bytes(reinterpret_cast<const char*>(data), size);
  if (kFormat == FileFormat::kMfem && bytes.find("INLINE") != absl::string_view::npos) {
    // Keep INLINE grids small (the reader allows kMaxInlineCells): no number of more than two digits.
    int run = 0;
    for (char c : bytes) {
      run = c >= '0' && c <= '9' ? run + 1 : 0;
      if (run > 2) return 0;
    }
  }
  absl::StatusOr<MeshFile> file = Parse(bytes);
  if (!file.ok()) {
    if (file.status().code() != absl::StatusCode::kInvalidArgument) std::abort();  // malformed input is just that
    return 0;
  }
  meshadapt::core::Mesh mesh = file->mesh;
  if (!meshadapt::core::Validate(&mesh).ok()) return 0;
  const absl::StatusOr<std::string> again = meshadapt::io::FormatMeshFile(*file, kFormat, {});
  if (!again.ok()) return 0;
  // What we write of a valid mesh reads back with the same nodes, cells and number of blocks (MFEM writes
  // a block id <= 0 as another id, Abaqus a negative one).
  const absl::StatusOr<MeshFile> back = Parse(*again);
  if (!back.ok() || back->mesh.coords != file->mesh.coords || back->mesh.cell2verts != file->mesh.cell2verts ||
      meshadapt::core::CountBlocks(back->mesh).size() != meshadapt::core::CountBlocks(file->mesh).size()) {
    std::abort();
  }
  return 0;
}
