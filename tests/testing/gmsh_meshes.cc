// SPDX-License-Identifier: Apache-2.0
#include "tests/testing/gmsh_meshes.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "absl/strings/str_cat.h"
#include "core/io/mesh_file.h"
#include "core/validate.h"
#include "gtest/gtest.h"

namespace meshadapt::testing {

absl::StatusOr<core::Mesh> MeshWithGmsh(const std::string& name, const std::string& geo, int dim) {
  const std::string base = absl::StrCat(::testing::TempDir(), "/", name);
  {
    std::ofstream out(base + ".geo");
    out << geo;
    if (!out) return absl::InternalError(absl::StrCat("cannot write ", base, ".geo"));
  }
  const std::string command =
      absl::StrCat("gmsh -", dim, " '", base, ".geo' -format msh41 -o '", base, ".msh' > '", base, ".log' 2>&1");
  if (std::system(command.c_str()) != 0) {
    std::ifstream log(base + ".log");
    std::stringstream text;
    text << log.rdbuf();
    return absl::InternalError(absl::StrCat("`", command, "` failed (is gmsh on PATH?): ", text.str()));
  }
  absl::StatusOr<io::MeshFile> file = io::ReadMeshFile(base + ".msh");
  if (!file.ok()) return file.status();
  core::Mesh mesh = std::move(file->mesh);
  if (absl::Status s = core::Validate(&mesh); !s.ok()) return s;
  return mesh;
}

namespace {

std::string QuadGeo(const std::string& shape, bool quasi_structured, double h) {
  return absl::StrCat(shape, quasi_structured ? "Mesh.Algorithm = 11;\n" : "Mesh.Algorithm = 6;\n",
                      "Mesh.RecombineAll = 1;\nMesh.SubdivisionAlgorithm = 0;\nMesh.CharacteristicLengthMax = ", h,
                      ";\n");
}

const char kPlateWithHole[] =
    "SetFactory(\"OpenCASCADE\");\nRectangle(1) = {0, 0, 0, 4, 2};\nDisk(2) = {1, 1, 0, 0.3};\n"
    "BooleanDifference{ Surface{1}; Delete; }{ Surface{2}; Delete; }\n";
const char kPerforatedPlate[] =
    "SetFactory(\"OpenCASCADE\");\nRectangle(1) = {0, 0, 0, 4, 2};\n"
    "Disk(2) = {0.8, 0.6, 0, 0.2};\nDisk(3) = {0.8, 1.4, 0, 0.2};\nDisk(4) = {2, 0.6, 0, 0.2};\n"
    "Disk(5) = {2, 1.4, 0, 0.2};\nDisk(6) = {3.2, 0.6, 0, 0.2};\nDisk(7) = {3.2, 1.4, 0, 0.2};\n"
    "BooleanDifference{ Surface{1}; Delete; }{ Surface{2:7}; Delete; }\n";
const char kLBracket[] =
    "SetFactory(\"OpenCASCADE\");\nRectangle(1) = {0, 0, 0, 3, 1.2};\nRectangle(2) = {0, 0, 0, 1.2, 3};\n"
    "BooleanUnion{ Surface{1}; Delete; }{ Surface{2}; Delete; }\nDisk(10) = {0.6, 2.4, 0, 0.25};\n"
    "BooleanDifference{ Surface{1}; Delete; }{ Surface{10}; Delete; }\n";

const core::Mesh* MeshOrDie(const std::string& name, const std::string& geo) {
  absl::StatusOr<core::Mesh> mesh = MeshWithGmsh(name, geo, 2);
  if (!mesh.ok()) {
    std::fprintf(stderr, "%s: %s\n", name.c_str(), std::string(mesh.status().message()).c_str());
    std::abort();
  }
  return new core::Mesh(*std::move(mesh));
}

}  // namespace

const core::Mesh& GmshRawPlateWithHole() {
  static const core::Mesh* mesh = MeshOrDie("raw_plate", QuadGeo(kPlateWithHole, false, 0.04));
  return *mesh;
}
const core::Mesh& GmshRawPlateWithHole10k() {
  static const core::Mesh* mesh = MeshOrDie("raw_plate_10k", QuadGeo(kPlateWithHole, false, 0.03));
  return *mesh;
}
const core::Mesh& GmshQuasiStructuredPlate() {
  static const core::Mesh* mesh = MeshOrDie("qs_plate", QuadGeo(kPlateWithHole, true, 0.05));
  return *mesh;
}
const core::Mesh& GmshRawPerforatedPlate() {
  static const core::Mesh* mesh = MeshOrDie("perforated", QuadGeo(kPerforatedPlate, false, 0.04));
  return *mesh;
}
const core::Mesh& GmshRawLBracket() {
  static const core::Mesh* mesh = MeshOrDie("l_bracket", QuadGeo(kLBracket, false, 0.04));
  return *mesh;
}

}  // namespace meshadapt::testing
