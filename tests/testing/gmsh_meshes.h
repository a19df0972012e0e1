// SPDX-License-Identifier: Apache-2.0
// Test meshes as users have them: a .geo script meshed by the gmsh executable on PATH inside the test.
#ifndef MESHADAPT_TESTS_TESTING_GMSH_MESHES_H_
#define MESHADAPT_TESTS_TESTING_GMSH_MESHES_H_

#include <string>

#include "absl/status/statusor.h"
#include "core/mesh.h"

namespace meshadapt::testing {

// Writes `geo` to <TempDir>/<name>.geo, runs `gmsh -<dim>` on it and reads the mesh (validated, so cells
// are oriented). Errors: gmsh missing or failing (its log is in the message), or a mesh that is not
// all-quad / all-hex. Deterministic: gmsh 4.8.4 gives the same mesh for the same script.
absl::StatusOr<core::Mesh> MeshWithGmsh(const std::string& name, const std::string& geo, int dim);

}  // namespace meshadapt::testing

#endif  // MESHADAPT_TESTS_TESTING_GMSH_MESHES_H_
