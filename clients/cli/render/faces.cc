// SPDX-License-Identifier: Apache-2.0
#include "clients/cli/render/faces.h"

#include <algorithm>
#include <cmath>

#include "core/adjacency.h"
#include "core/status_macros.h"

namespace meshadapt::render {
namespace {

using Vec = std::array<double, 3>;

double Dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec Sub(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec Cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Vec Point(const core::Mesh& mesh, core::Id v) {
  const double* x = &mesh.coords[3 * static_cast<size_t>(v)];
  return {x[0], x[1], x[2]};
}

// The light comes from over the viewer's upper right shoulder, so faces of a box get three brightnesses.
Vec LightOf(const Camera& c) {
  Vec l;
  for (int k = 0; k < 3; ++k) l[k] = c.toward[k] + 0.5 * c.up[k] + 0.35 * c.right[k];
  const double n = std::sqrt(Dot(l, l));
  for (double& x : l) x /= n;
  return l;
}

// Projects the quad `v` (4 nodes) of `cell`; `outward`: a point behind the face (the cell centroid) to
// orient its normal, or null for a two-sided face. False when the face is culled.
bool Project(const core::Mesh& mesh, const core::Id* v, core::Id cell, const Camera& camera, const Vec& light,
             const Vec* behind, ScreenFace* out) {
  std::array<Vec, 4> p;
  Vec centroid = {0, 0, 0};
  for (int i = 0; i < 4; ++i) {
    p[i] = Point(mesh, v[i]);
    for (int k = 0; k < 3; ++k) centroid[k] += p[i][k] / 4;
  }
  Vec normal = Cross(Sub(p[2], p[0]), Sub(p[3], p[1]));
  const double length = std::sqrt(Dot(normal, normal));
  if (length > 0) {
    for (double& x : normal) x /= length;
  }
  if (behind != nullptr) {
    if (Dot(normal, Sub(centroid, *behind)) < 0) {
      for (double& x : normal) x = -x;
    }
    if (Dot(normal, camera.toward) <= 1e-9) return false;
  }
  // 1 for a face square to the viewer (its colour is the legend's), darker as it turns from the light.
  const double facing = behind != nullptr ? Dot(normal, light) : std::abs(Dot(normal, light));
  out->light = std::min(1.0, 0.62 + 0.38 * std::max(0.0, facing) / Dot(camera.toward, light));
  for (int i = 0; i < 4; ++i) {
    out->xy[2 * i] = Dot(p[i], camera.right);
    out->xy[2 * i + 1] = Dot(p[i], camera.up);
  }
  out->depth = Dot(centroid, camera.toward);
  out->cell = cell;
  return true;
}

}  // namespace

absl::StatusOr<std::vector<ScreenFace>> VisibleFaces(const core::Mesh& mesh, const Camera& camera) {
  const Vec light = LightOf(camera);
  std::vector<ScreenFace> faces;
  ScreenFace face;
  if (mesh.cell_type == core::CellType::kQuad4) {
    faces.reserve(mesh.ncells());
    for (core::Id c = 0; c < mesh.ncells(); ++c) {
      if (Project(mesh, mesh.cell(c), c, camera, light, nullptr, &face)) faces.push_back(face);
    }
  } else {
    ASSIGN_OR_RETURN(const std::vector<core::Id> facet2opp, core::BuildFacetAdjacency(mesh));
    const int per = core::FacetsPerCell(mesh.cell_type);
    for (core::Id f = 0; f < static_cast<core::Id>(facet2opp.size()); ++f) {
      if (facet2opp[f] != core::kNone) continue;
      const core::Id c = f / per;
      Vec centroid = {0, 0, 0};
      for (int i = 0; i < 8; ++i) {
        const Vec p = Point(mesh, mesh.cell(c)[i]);
        for (int k = 0; k < 3; ++k) centroid[k] += p[k] / 8;
      }
      core::Id fv[4];
      core::FacetVerts(mesh, f, fv);
      if (Project(mesh, fv, c, camera, light, &centroid, &face)) faces.push_back(face);
    }
  }
  std::stable_sort(faces.begin(), faces.end(),
                   [](const ScreenFace& a, const ScreenFace& b) { return a.depth < b.depth; });
  return faces;
}

}  // namespace meshadapt::render
