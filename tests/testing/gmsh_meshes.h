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

// The 2D test parts, meshed once per process; a gmsh failure prints its log and aborts (never a silent pass).
// Raw: blossom recombination (Algorithm 6, RecombineAll), no subdivision.
const core::Mesh& GmshRawPlateWithHole();      // 4 x 2 plate, hole r 0.3 at (1, 1), h 0.04: 5621 quads
const core::Mesh& GmshRawPlateWithHole10k();   // the same plate, raw, h 0.03: about 10k quads
const core::Mesh& GmshQuasiStructuredPlate();  // the same plate, Algorithm 11, h 0.05: 3793 quads
const core::Mesh& GmshRawPerforatedPlate();    // 4 x 2 plate, six holes r 0.2, h 0.04
const core::Mesh& GmshRawLBracket();           // 3 x 3 L, arms 1.2 wide, bolt hole r 0.25 at (0.6, 2.4), h 0.04

}  // namespace meshadapt::testing

#endif  // MESHADAPT_TESTS_TESTING_GMSH_MESHES_H_
