// SPDX-License-Identifier: Apache-2.0
// Solution fields carried from an input mesh onto its coarsened output (issue 18).
//
// Only the changed part costs anything: an output cell whose nodes are the images of its source cell's
// nodes, none of them moved, is unchanged and copies its values; every other output cell is "changed".
// Point fields: an output node that an input node became without moving keeps that node's value; any
// other node gets the input field at its position, located in the changed input cells and interpolated
// with the cell's bilinear / trilinear shape functions (so a field linear in x stays exact to round-off,
// also for a node a boundary slide put slightly outside every input cell: the map is extrapolated).
// Cell fields: each changed output cell gets the volume average of the input field over it, from
// quadrature points located in the input; a correction spread by volume then makes the integral over the
// changed output cells equal to the integral over the changed input cells. Constants stay constant
// exactly where the changed part keeps its volume (averages are taken relative to the first point's
// value; see FieldTransferReport::volume_before). Categorical fields (material ids)
// take the value that covers most of the cell's volume (ties: the smallest value).
#ifndef MESHADAPT_CORE_FIELD_TRANSFER_H_
#define MESHADAPT_CORE_FIELD_TRANSFER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/ids.h"
#include "core/mesh.h"

namespace meshadapt::core {

enum class CellFieldKind : uint8_t {
  kConservative,  // a density: integral kept
  kCategorical,   // integer labels: majority by volume
};

// What a transfer did to one field. Integrals are over the changed cells (the unchanged ones copy, so
// the whole-mesh integral differs by exactly the same amount). For point fields they are integrals of
// the interpolated field, reported and not enforced.
struct FieldTransferReport {
  double integral_before = 0;     // per component summed: over the changed input cells
  double integral_after = 0;      // over the changed output cells
  // Area / volume of the changed cells before and after: equal to round-off unless boundary nodes slid
  // on a curved boundary. Then a conservative field cannot also keep constants: the integral wins, and a
  // constant c comes out as c * volume_before / volume_after on the changed cells.
  double volume_before = 0, volume_after = 0;
  double max_change_unmoved = 0;  // largest |value change| at an unmoved node / unchanged cell (0)
  int64_t extrapolated = 0;       // output nodes or quadrature points found outside every input cell
};

class FieldTransfer {
 public:
  // `old_verts2new_verts` and `new_cells2old_cells` are CoarsenResult's provenance maps. Locates the
  // moved output nodes and the quadrature points of the changed output cells once; each field then costs
  // what its changed part costs. INVALID_ARGUMENT when the maps do not fit the meshes.
  static absl::StatusOr<FieldTransfer> Build(const Mesh& input, const Mesh& output,
                                             const std::vector<Id>& old_verts2new_verts,
                                             const std::vector<Id>& new_cells2old_cells);

  // `values`: input.nverts() * components, interleaved per node. Returns output.nverts() * components.
  absl::StatusOr<std::vector<double>> PointField(absl::Span<const double> values, int components,
                                                 FieldTransferReport* report = nullptr) const;
  // `values`: input.ncells() * components. Returns output.ncells() * components. kCategorical takes one
  // component of integral values.
  absl::StatusOr<std::vector<double>> CellField(absl::Span<const double> values, int components,
                                                CellFieldKind kind, FieldTransferReport* report = nullptr) const;

  int64_t changed_output_cells() const { return static_cast<int64_t>(changed_out_.size()); }
  int64_t changed_input_cells() const { return static_cast<int64_t>(changed_in_.size()); }
  int64_t located_nodes() const { return static_cast<int64_t>(located_node_.size()); }

 private:
  // An input cell and reference coordinates in it ([-1, 1]^dim; outside when extrapolated).
  struct Location {
    Id cell = kNone;
    double xi[3] = {0, 0, 0};
    bool inside = true;
  };
  // A quadrature point of a changed output cell: where it lies in the input and its weight (|J| w).
  struct QuadPoint {
    Location at;
    double weight = 0;  // in the output cell
  };

  const Mesh* input_ = nullptr;
  const Mesh* output_ = nullptr;
  Id ninput_verts_ = 0, ninput_cells_ = 0, noutput_verts_ = 0, noutput_cells_ = 0;
  std::vector<Id> node_source_;      // output node -> unmoved input node, or kNone
  std::vector<Id> located_node_;     // output nodes that are not unmoved
  std::vector<Location> node_at_;    // their locations
  std::vector<Id> cell_source_;      // output cell -> input cell it copies, or kNone (changed)
  std::vector<Id> changed_out_;      // changed output cells, increasing
  std::vector<Id> changed_in_;       // input cells no unchanged output cell copies, increasing
  std::vector<int64_t> qp_offsets_;  // changed_out_.size() + 1 offsets into qp_
  std::vector<QuadPoint> qp_;
  std::vector<double> changed_in_volume_;  // per changed input cell (same order)
  std::vector<double> changed_out_volume_;
};

enum class FieldAssociation : uint8_t { kPoint, kCell };

// A named field of a mesh: nverts() or ncells() tuples of `components` values, interleaved.
struct Field {
  std::string name;
  FieldAssociation association = FieldAssociation::kPoint;
  int components = 1;
  CellFieldKind kind = CellFieldKind::kConservative;  // cell fields only
  std::vector<double> values;
  bool operator==(const Field&) const = default;
};

// INVALID_ARGUMENT ("field 'T': ...") unless `field` has a name, 1 to 9 components, one tuple per node (or
// cell) of a mesh of nverts nodes and ncells cells, finite values, and integral values when categorical.
absl::Status CheckField(const Field& field, Id nverts, Id ncells);

// Every field through `transfer`, in order; reports (may be null) gets one entry per field. Errors are
// INVALID_ARGUMENT prefixed with the field's name ("field 'T': ...").
absl::StatusOr<std::vector<Field>> TransferFields(const FieldTransfer& transfer, const std::vector<Field>& fields,
                                                  std::vector<FieldTransferReport>* reports = nullptr);

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_FIELD_TRANSFER_H_
