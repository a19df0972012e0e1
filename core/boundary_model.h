// SPDX-License-Identifier: Apache-2.0
// The input boundary, kept for a run: split into smooth parts by a feature angle, with feature curves and
// corners, and a spatial index for closest-point queries. Passes and the smoother ask it what a boundary
// node may do (merge, slide, nothing) and put moved nodes back onto the INPUT boundary, so it never drifts.
//
// QUAD4 (2D, z ignored): the boundary is the set of boundary edges. A node is a corner where the boundary
// turns by more than the feature angle, where its number of boundary edges is not 2, or where two blocks
// meet on the boundary; the edges between corners form the smooth parts (a loop with no corner is one
// part). There are no feature curves in 2D.
// HEX8 (3D): the boundary is the set of boundary quads (each split into two triangles for projection).
// A boundary edge is a feature edge when the dihedral angle between its two faces' normals exceeds the
// feature angle, when it does not have exactly two boundary faces, or when its faces belong to different
// blocks (a block interface reaching the boundary). Smooth parts: faces joined across non-feature edges.
// Feature curves: chains of feature edges between corners (a closed chain without one is one curve);
// corners: nodes with a number of feature edges other than 0 or 2, and nodes where a curve turns by more
// than the feature angle.
// Block interfaces inside the mesh are not part of the model (their nodes keep today's exact rules).
#ifndef MESHADAPT_CORE_BOUNDARY_MODEL_H_
#define MESHADAPT_CORE_BOUNDARY_MODEL_H_

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "absl/status/statusor.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

struct BoundaryModelOptions {
  // Boundary edges (2D: the turn at a node; 3D: the dihedral angle between face normals) turning by more
  // than this are features. 45 degrees as MMG's -ar: a polar grid needs 360/n per node (7.5 degrees for
  // n = 48), a box corner is 90, a hexagonal prism edge 60.
  double feature_angle_deg = 45;
  // The tolerance for the distance of the output boundary to the input boundary: > 0 an absolute
  // distance, else kDefaultHausdFactor times the length of the nearest input boundary element.
  double hausd = 0;
};

// Default Hausdorff tolerance relative to the local input boundary edge length: a 2:1 merge on a circle
// of n segments deviates by about (pi / n) x h, so 0.1 allows one level down to n = 32 segments per turn.
inline constexpr double kDefaultHausdFactor = 0.1;

enum class BoundaryKind : uint8_t { kInterior = 0, kSmooth = 1, kFeature = 2, kCorner = 3 };

// What a node is to the model. id: the smooth part (kSmooth), the feature curve (kFeature); -1 otherwise.
struct BoundaryClass {
  BoundaryKind kind = BoundaryKind::kInterior;
  int32_t id = -1;
  bool operator==(const BoundaryClass&) const = default;
};

class BoundaryModel {
 public:
  // Built from a valid, conforming input mesh. Errors: INVALID_ARGUMENT for a non-conforming mesh or a
  // feature angle outside [0, 180].
  // facet2opp (may be null: built here): BuildFacetAdjacency(mesh), when the caller has it already.
  static absl::StatusOr<BoundaryModel> Build(const Mesh& mesh, const BoundaryModelOptions& options = {},
                                             const std::vector<Id>* facet2opp = nullptr);

  CellType cell_type() const { return type_; }
  int32_t nparts() const { return nparts_; }
  int32_t ncurves() const { return ncurves_; }
  const BoundaryModelOptions& options() const { return options_; }

  // The class of node v of the input mesh.
  BoundaryClass InputClass(Id v) const { return input_class_[v]; }

  // Classes of the nodes of a mesh derived from the input (a pass's result or a submesh: its boundary lies
  // on or within hausd of the input's, plus, for a submesh, cut facets far from it). facet2opp from
  // BuildFacetAdjacency(mesh). A boundary facet is on the input boundary when its nodes are within
  // min(hausd, 0.25 x the local edge length) of it (merged nodes are off it until projected) and its
  // centroid within 0.3 local edge lengths; it then belongs to the part of the nearest input element
  // (facet_part, -1 for a cut facet). Nodes: at an input corner (1e-6 of the local edge length) or on
  // facets of several parts or of a cut -> kCorner; 3D, within that tolerance of an input feature curve ->
  // kFeature; else kSmooth(part).
  // facet_part may be null.
  std::vector<BoundaryClass> Classify(const Mesh& mesh, const std::vector<Id>& facet2opp,
                                      std::vector<int32_t>* facet_part = nullptr) const;
  // The smooth part of the input element nearest to p, and that element's distance (2D: z ignored).
  int32_t NearestPart(const double* p, double* distance = nullptr) const;

  // p put back onto the input boundary for a node of class c: the closest point of part c.id (kSmooth), of
  // curve c.id (kFeature); p itself for kInterior and kCorner (corners never move).
  std::array<double, 3> Project(const BoundaryClass& c, const double* p) const;
  // Distance of p to the whole input boundary.
  double Distance(const double* p) const;
  // The length of the input boundary element nearest to p (3D: the square root of its area).
  double LocalSize(const double* p) const;
  // The deviation allowed at p (options().hausd, or kDefaultHausdFactor x LocalSize(p)).
  double Hausd(const double* p) const;

  // A boundary facet's deviation (pts: n = 2 segment ends, QUAD4, z ignored; n = 4 quad corners, HEX8):
  // the largest ratio of the distance to the input boundary to Hausd there, over points sampled on it (its
  // corners, edge midpoints and quarter points, and for quads the centres of its two triangles along the
  // better diagonal); max_distance (may be null) gets the largest distance.
  double FacetDeviation(const std::array<double, 3>* pts, int n, double* max_distance = nullptr) const;

  // The node's part is straight (2D) / planar (3D), or its feature curve straight (to 1e-12 relative): moves
  // along it need no deviation check. False for interior nodes and corners.
  bool IsFlat(const BoundaryClass& c) const;

  // Input corner nodes and feature-curve nodes (for diagnostics).
  int64_t ncorner_nodes() const { return ncorner_nodes_; }
  int64_t nfeature_nodes() const { return nfeature_nodes_; }

  // One primitive of the index: a segment (c == b) or a triangle, with its part or curve id and the size
  // of its input element. Public for the .cc's helpers only.
  struct Prim {
    std::array<double, 3> a, b, c;
    int32_t id;
    double size;
    bool segment;
  };
  // A uniform grid of primitive bounding boxes.
  struct Index {
    std::array<double, 3> lo{}, cell{1, 1, 1};
    std::array<int32_t, 3> dims{1, 1, 1};
    std::vector<Id> off, items;  // CSR: grid cell -> primitives
    std::vector<Prim> prims;
    void Build(std::vector<Prim> p, int dim);
    double max_size = 0;  // the largest primitive size
    // Closest primitive to p with id == only (only < 0: any) within max_dist; its index (or -1: none that
    // near) and the closest point. The bound keeps queries far from the boundary (cut facets) cheap.
    int64_t Nearest(const double* p, int32_t only, std::array<double, 3>* at, double* dist,
                    double max_dist = std::numeric_limits<double>::infinity()) const;
  };

 private:
  CellType type_ = CellType::kQuad4;
  BoundaryModelOptions options_;
  int32_t nparts_ = 0, ncurves_ = 0;
  std::vector<BoundaryClass> input_class_;
  std::vector<std::array<double, 3>> corners_;  // positions of the input corners
  Index surface_;                               // boundary edges (2D) / triangles (3D), id = part
  Index curves_;                                // 3D feature edges, id = curve
  Index corner_index_;                          // corners as degenerate segments, id = corner number
  int64_t ncorner_nodes_ = 0, nfeature_nodes_ = 0;
  std::vector<uint8_t> part_flat_, curve_straight_;
  double OnTolerance(double size) const;
};

// The area (QUAD4) or volume (HEX8, faces split into four triangles at their centroids) of a mesh.
double MeshMeasure(const Mesh& mesh);
// One cell's share of MeshMeasure (summed in cell order, these give it bit for bit).
double CellMeasure(const Mesh& mesh, Id c);

// The largest distance to the input boundary of points sampled on the boundary facets of `mesh`
// (FacetDeviation), and the largest ratio of it to model.Hausd there.
// facet_mask (may be empty): only the facets f with facet_mask[f] != 0; bad_facet (may be null): set to 1
// where the ratio exceeds 1.
struct Deviation {
  double max = 0, max_ratio = 0;
};
Deviation BoundaryDeviation(const BoundaryModel& model, const Mesh& mesh, const std::vector<Id>& facet2opp,
                            const std::vector<uint8_t>& facet_mask, std::vector<uint8_t>* bad_facet);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_BOUNDARY_MODEL_H_
