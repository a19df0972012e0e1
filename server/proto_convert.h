// SPDX-License-Identifier: Apache-2.0
// The Coarsen request stream to a job: the header's options checked, the mesh assembled from its chunks.
#ifndef MESHADAPT_SERVER_PROTO_CONVERT_H_
#define MESHADAPT_SERVER_PROTO_CONVERT_H_

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/coarsen.h"
#include "core/mesh.h"
#include "core/size_field.h"
#include "meshadapt/v1/meshadapt.pb.h"
#include "proto/wire/mesh_wire.h"

namespace meshadapt::server {

namespace v1 = ::meshadapt::v1;

// What a header asks for.
struct CoarsenSpec {
  std::string request_id;  // the caller's; empty if none given
  core::CellType cell_type = core::CellType::kQuad4;
  uint64_t node_count = 0;
  uint64_t cell_count = 0;
  bool dry_run = false;
  int levels = 1;
  double feature_angle_deg = 45;  // header.options.feature_angle_deg (unset: 45)
  double hausd = 0;               // header.options.hausd
  std::optional<core::Region> region;  // set unless dry_run or size_field (checked if given with dry_run)
  // header.size_field: node / cell values are filled in by RequestAssembler::Finish; a side-set threshold
  // has side_set_id set (naming one of `sets`) and its facets resolved by the job.
  std::shared_ptr<core::SizeField> size_field;
  uint64_t target_size_count = 0;  // MeshChunk.target_sizes values the stream brings
  // header.mesh.fields, carried onto the output (core/field_transfer.h); their values are filled in by
  // RequestAssembler::Finish.
  std::vector<core::Field> fields;
  uint64_t field_value_count = 0;  // MeshChunk.field_values values the stream brings
  size_t max_chunk_bytes = wire::kDefaultChunkBytes;
  core::MeshSets sets;  // header.mesh.sets
  // header.piece (a region-only request): ids checked against the counts; the job makes the flags.
  struct Piece {
    std::vector<uint32_t> frozen_nodes, frozen_cells;
    double input_min_quality = 1;
  };
  std::optional<Piece> piece;
  // header.operation (UNSPECIFIED read as COARSEN) and header.refine, defaults applied. For ADAPT, `levels`
  // is the most coarsening levels per round and refine_levels the most refinement levels per round.
  v1::Operation operation = v1::OPERATION_COARSEN;
  int refine_levels = 1;
  double size_ratio = 1.4142135623730951;
  bool smooth_templates = true;
  int rounds = 3;
};

// Checks a header: the mesh header (wire::MeshAssembler::Start's rules), levels in 1..kMaxLevels (0 is 1;
// with a size field 8), a region unless dry_run or a size field (wire::RegionFromProto; not both a region
// and a size field), the size field (wire::SizeFieldFromProto; a side_set_id must name a side set of
// header.mesh.sets), smoothing not switched off (UNIMPLEMENTED), the request id at most 128 characters,
// the operation and its settings (RefineSettings: levels 1..8, size_ratio > 1, rounds 1..16; REFINE takes no
// options.levels, ADAPT a size field; refine settings need REFINE or ADAPT). max_chunk_bytes is capped at
// `max_message_bytes`. INVALID_ARGUMENT naming the
// field otherwise.
absl::StatusOr<CoarsenSpec> SpecFromHeader(const v1::CoarsenHeader& header, size_t max_message_bytes);

// The request stream's state machine: one header, then chunks. Also what the fuzzer drives.
class RequestAssembler {
 public:
  explicit RequestAssembler(size_t max_message_bytes) : max_message_bytes_(max_message_bytes) {}

  // INVALID_ARGUMENT for a message out of place (a chunk before the header, a second header, an empty
  // message) and for whatever SpecFromHeader or wire::MeshAssembler::Add refuse.
  absl::Status Add(const v1::CoarsenRequest& request);
  bool has_header() const { return spec_.has_value(); }
  const CoarsenSpec& spec() const { return *spec_; }
  // The mesh, at the end of the stream: INVALID_ARGUMENT ("truncated stream") if the header or data are
  // missing, for a target size that is not finite and positive (wire::CheckTargetSizes) or a field value
  // that is not finite (naming the field and the node or cell). Moves the target sizes into
  // spec().size_field and the field values into spec().fields.
  absl::StatusOr<core::Mesh> Finish();

 private:
  size_t max_message_bytes_;
  std::optional<CoarsenSpec> spec_;
  wire::MeshAssembler mesh_;
};

}  // namespace meshadapt::server

#endif  // MESHADAPT_SERVER_PROTO_CONVERT_H_
