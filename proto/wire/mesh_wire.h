// SPDX-License-Identifier: Apache-2.0
// Mesh <-> meshadapt.v1 chunks, and the mesh checksum: what the server and the clients share on the wire.
#ifndef MESHADAPT_PROTO_WIRE_MESH_WIRE_H_
#define MESHADAPT_PROTO_WIRE_MESH_WIRE_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/coarsen.h"
#include "core/field_transfer.h"
#include "core/mesh.h"
#include "core/size_field.h"
#include "meshadapt/v1/meshadapt.pb.h"

namespace meshadapt::wire {

namespace v1 = ::meshadapt::v1;

// Default and smallest chunk message sizes (serialized bytes, CoarsenRequest / CoarsenResponse wrapper
// included).
inline constexpr size_t kDefaultChunkBytes = size_t{1} << 20;
inline constexpr size_t kMinChunkBytes = 1024;

v1::CellType CellTypeToProto(core::CellType type);
// INVALID_ARGUMENT naming the value for CELL_TYPE_UNSPECIFIED or a number this API does not know.
absl::StatusOr<core::CellType> CellTypeFromProto(int value);

// Cell type and counts of `mesh`.
v1::MeshHeader MakeMeshHeader(const core::Mesh& mesh);

// core::CoarsenResult's maps, as the response carries them.
struct Provenance {
  std::vector<core::Id> old_verts2new_verts;  // input nverts() entries
  std::vector<core::Id> new_cells2old_cells;  // output ncells() entries
};

// Cuts a mesh (and, given, its provenance) into MeshChunk messages, each serializing inside its
// CoarsenRequest / CoarsenResponse to at most `max_chunk_bytes` (clamped to at least kMinChunkBytes):
// coordinates, connectivity, block ids, then the target sizes (requests) or the provenance maps (responses),
// then each field's values (MeshHeader.fields, see FieldsToHeader), several arrays per chunk where one ends. `mesh`, `provenance` and `target_sizes` must outlive the chunker.
class MeshChunker {
 public:
  MeshChunker(const core::Mesh* mesh, size_t max_chunk_bytes, const Provenance* provenance = nullptr,
              const std::vector<double>* target_sizes = nullptr, const std::vector<core::Field>* fields = nullptr);
  bool Done() const;
  // Fills `chunk` (cleared first) with the next slice. Precondition: !Done().
  void Next(v1::MeshChunk* chunk);
  uint64_t chunks_made() const { return sequence_; }

 private:
  const core::Mesh* mesh_;
  const Provenance* provenance_;
  // Fills the provenance slices; false while they are not all sent.
  bool NextProvenance(v1::MeshChunk* chunk, size_t& budget);
  const std::vector<double>* target_sizes_;
  const std::vector<core::Field>* fields_;  // null when none
  std::vector<size_t> field_done_;
  size_t payload_bytes_;  // value bytes per chunk, framing subtracted
  size_t done_[6] = {0, 0, 0, 0, 0, 0};
  uint64_t sequence_ = 0;
};

// Builds a mesh from a header and its chunks, checking as they come: sequence numbers without gaps, each
// array's offset equal to what has arrived, no array longer than the header announces, node ids that fit
// 32-bit ids. Everything else (ids in range, NaN, orientation...) is core::Validate's job.
class MeshAssembler {
 public:
  // INVALID_ARGUMENT for an unknown cell type, zero counts, or counts past 32-bit ids (core::CheckCounts).
  // `provenance_nodes`: the input node count when this is a response that may carry provenance; -1 for a
  // request, which must not. `target_sizes`: how many MeshChunk.target_sizes values a request brings (its
  // size field's node or cell count), 0 for none.
  absl::Status Start(const v1::MeshHeader& header, int64_t provenance_nodes = -1, uint64_t target_sizes = 0);
  // INVALID_ARGUMENT naming the chunk and the array for any inconsistency. Precondition: Start succeeded.
  absl::Status Add(const v1::MeshChunk& chunk);
  bool Complete() const;
  // The mesh; INVALID_ARGUMENT naming the first incomplete array ("truncated") if not Complete().
  // `provenance` (may be null) gets the maps: as received, or the identity when the header said none.
  absl::StatusOr<core::Mesh> Take(Provenance* provenance = nullptr);
  // The target sizes received (after Take).
  std::vector<double> TakeTargetSizes() { return std::move(target_sizes_); }
  // The fields of header.fields with their values (after Take).
  std::vector<core::Field> TakeFields() { return std::move(fields_); }
  const std::vector<core::Field>& fields() const { return fields_; }

  core::CellType cell_type() const { return mesh_.cell_type; }
  uint64_t node_count() const { return nodes_; }
  uint64_t cell_count() const { return cells_; }
  uint64_t chunks_received() const { return next_sequence_; }

 private:
  size_t Size(int array) const;
  core::Mesh mesh_;
  Provenance provenance_;
  std::vector<double> target_sizes_;
  std::vector<core::Field> fields_;
  std::vector<size_t> field_totals_;
  uint64_t nodes_ = 0, cells_ = 0;
  size_t total_[6] = {0, 0, 0, 0, 0, 0};
  bool has_provenance_ = false;
  int64_t provenance_nodes_ = -1;
  uint64_t next_sequence_ = 0;
};

// Solution fields on the wire: MeshHeader.fields (names, association, components, kind; values travel in
// MeshChunk.field_values). FieldsFromHeader gives the fields without values, INVALID_ARGUMENT naming
// header.mesh.fields[i] for an empty or repeated name, a bad association or kind, more than 9 components.
void FieldsToHeader(const std::vector<core::Field>& fields, v1::MeshHeader* header);
absl::StatusOr<std::vector<core::Field>> FieldsFromHeader(const v1::MeshHeader& header);
// CoarsenDiagnostics.field_transfers, one per field.
void FieldReportsToProto(const std::vector<core::Field>& fields, const std::vector<core::FieldTransferReport>& reports,
                         v1::CoarsenDiagnostics* out);

// A region on the wire. Cell lists go as ranges of consecutive ids, in the list's order, so long runs are
// cheap and the expansion on the other side gives the same list.
void RegionToProto(const core::Region& region, v1::Region* out);
// The core region; cell ranges are expanded, each stopping at its first id >= cell_count (that id is kept,
// so core::SelectRegion names it). INVALID_ARGUMENT for no kind set, a backwards range, or a list expanding
// to more than 4 * cell_count + 1024 ids.
absl::StatusOr<core::Region> RegionFromProto(const v1::Region& region, uint64_t cell_count);

// A size field on the wire. ToProto: node / cell values become a SizeValues marker (the values go in the
// chunks: MeshChunker's target_sizes); threshold facets must name their side set (side_set_id), else
// INVALID_ARGUMENT.
absl::Status SizeFieldToProto(const core::SizeField& field, v1::SizeField* out);
// The core field (values empty: they arrive in the chunks; a side-set threshold has side_set_id set and
// facet_nodes empty). INVALID_ARGUMENT naming the field (header.size_field...) for no kind, no threshold
// source, a point list that is empty, sizes that are not finite and positive, lo > hi (on x and y only for
// QUAD4), radius <= 0, thickness < 0, or distances out of order. The node / cell values are checked by
// CheckTargetSizes.
absl::StatusOr<core::SizeField> SizeFieldFromProto(const v1::SizeField& field, core::CellType cell_type);
// How many MeshChunk.target_sizes values `field` needs: node_count, cell_count or 0.
uint64_t TargetSizeCount(const v1::SizeField& field, uint64_t node_count, uint64_t cell_count);
// INVALID_ARGUMENT naming the first value (target_sizes[i]) that is not finite and positive.
absl::Status CheckTargetSizes(const std::vector<double>& values);

// core::CoarsenDiagnostics <-> v1::CoarsenDiagnostics, field for field.
void DiagnosticsToProto(const core::CoarsenDiagnostics& diagnostics, v1::CoarsenDiagnostics* out);
core::CoarsenDiagnostics DiagnosticsFromProto(const v1::CoarsenDiagnostics& diagnostics);
void SizeFitToProto(const core::SizeFit& fit, v1::SizeFit* out);
core::SizeFit SizeFitFromProto(const v1::SizeFit& fit);

// core::MeshSets <-> v1::MeshSets. FromProto: INVALID_ARGUMENT for arrays of different lengths or ids past
// 32 bits (core::ValidateSets checks them against the mesh).
void SetsToProto(const core::MeshSets& sets, v1::MeshSets* out);
absl::StatusOr<core::MeshSets> SetsFromProto(const v1::MeshSets& sets);

// Bytes of the mesh's arrays (coordinates, connectivity, block ids) as they sit in memory.
uint64_t MeshArrayBytes(core::CellType type, uint64_t nodes, uint64_t cells);

// SHA-256 of the mesh's canonical little-endian bytes (layout in meshadapt.proto).
std::array<uint8_t, 32> MeshSha256(const core::Mesh& mesh);
std::string ToHex(const std::string& bytes);

}  // namespace meshadapt::wire

#endif  // MESHADAPT_PROTO_WIRE_MESH_WIRE_H_
