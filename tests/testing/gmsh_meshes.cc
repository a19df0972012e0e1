// SPDX-License-Identifier: Apache-2.0
#include "tests/testing/gmsh_meshes.h"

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

}  // namespace meshadapt::testing
