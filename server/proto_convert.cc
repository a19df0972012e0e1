// SPDX-License-Identifier: Apache-2.0
#include "server/proto_convert.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/server_options.h"

namespace meshadapt::server {
namespace {

// core::Refine's level limit, core::Adapt's rounds limit on the wire.
constexpr int kMaxRefineLevels = 8;
constexpr int kMaxRounds = 16;

// header.operation and header.refine into the spec: the settings' defaults, their ranges, and which
// operation takes what.
absl::Status OperationFromHeader(const v1::CoarsenHeader& header, CoarsenSpec* spec) {
  switch (header.operation()) {
    case v1::OPERATION_UNSPECIFIED:
    case v1::OPERATION_COARSEN:
      spec->operation = v1::OPERATION_COARSEN;
      break;
    case v1::OPERATION_REFINE:
    case v1::OPERATION_ADAPT:
      spec->operation = header.operation();
      break;
    default:
      return absl::InvalidArgumentError(absl::StrCat("header.operation is ", static_cast<int>(header.operation()),
                                                     "; it must be COARSEN, REFINE or ADAPT"));
  }
  const v1::RefineSettings& refine = header.refine();
  if (spec->operation == v1::OPERATION_COARSEN) {
    if (header.has_refine()) {
      return absl::InvalidArgumentError("header.refine is for operation REFINE or ADAPT, not COARSEN");
    }
    return absl::OkStatus();
  }
  const bool adapt = spec->operation == v1::OPERATION_ADAPT;
  if (adapt && !header.has_size_field()) {
    return absl::InvalidArgumentError("operation ADAPT takes header.size_field (and no header.region)");
  }
  if (!adapt && header.options().levels() != 0) {
    return absl::InvalidArgumentError(absl::StrCat("header.options.levels is ", header.options().levels(),
                                                   "; operation REFINE counts its levels in header.refine.levels"));
  }
  spec->refine_levels = refine.levels() != 0 ? refine.levels() : (header.has_size_field() ? 3 : 1);
  if (spec->refine_levels < 1 || spec->refine_levels > kMaxRefineLevels) {
    return absl::InvalidArgumentError(
        absl::StrCat("header.refine.levels is ", refine.levels(), "; it must be 1 to ", kMaxRefineLevels));
  }
  if (refine.size_ratio() != 0) {
    if (adapt) return absl::InvalidArgumentError("header.refine.size_ratio is for operation REFINE, not ADAPT");
    if (!(refine.size_ratio() > 1) || !std::isfinite(refine.size_ratio())) {
      return absl::InvalidArgumentError(
          absl::StrCat("header.refine.size_ratio is ", refine.size_ratio(), "; it must be finite and > 1"));
    }
    spec->size_ratio = refine.size_ratio();
  }
  if (refine.has_smoothing()) {
    if (adapt) return absl::InvalidArgumentError("header.refine.smoothing is for operation REFINE, not ADAPT");
    spec->smooth_templates = refine.smoothing();
  }
  if (refine.rounds() != 0) {
    if (!adapt) return absl::InvalidArgumentError("header.refine.rounds is for operation ADAPT, not REFINE");
    if (refine.rounds() < 1 || refine.rounds() > kMaxRounds) {
      return absl::InvalidArgumentError(
          absl::StrCat("header.refine.rounds is ", refine.rounds(), "; it must be 1 to ", kMaxRounds));
    }
    spec->rounds = refine.rounds();
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<CoarsenSpec> SpecFromHeader(const v1::CoarsenHeader& header, size_t max_message_bytes) {
  CoarsenSpec spec;
  absl::StatusOr<core::CellType> type = wire::CellTypeFromProto(header.mesh().cell_type());
  if (!type.ok()) return type.status();
  spec.cell_type = *type;
  spec.node_count = header.mesh().node_count();
  spec.cell_count = header.mesh().cell_count();
  if (header.request_id().size() > 128) {
    return absl::InvalidArgumentError(
        absl::StrCat("header.request_id has ", header.request_id().size(), " characters; at most 128"));
  }
  spec.request_id = header.request_id();
  absl::StatusOr<core::MeshSets> sets = wire::SetsFromProto(header.mesh().sets());
  if (!sets.ok()) return absl::InvalidArgumentError(absl::StrCat("header.mesh.", sets.status().message()));
  spec.sets = *std::move(sets);
  absl::StatusOr<std::vector<core::Field>> fields = wire::FieldsFromHeader(header.mesh());
  if (!fields.ok()) return fields.status();
  spec.fields = *std::move(fields);
  for (const core::Field& f : spec.fields) {
    spec.field_value_count +=
        static_cast<uint64_t>(f.components) *
        (f.association == core::FieldAssociation::kPoint ? spec.node_count : spec.cell_count);
  }
  const v1::CoarsenOptions& options = header.options();
  if (absl::Status s = OperationFromHeader(header, &spec); !s.ok()) return s;
  spec.dry_run = options.dry_run();
  spec.levels = options.levels() == 0 ? (header.has_size_field() ? 8 : 1) : options.levels();
  if (spec.levels < 1 || spec.levels > kMaxLevels) {
    return absl::InvalidArgumentError(
        absl::StrCat("header.options.levels is ", options.levels(), "; it must be 1 to ", kMaxLevels));
  }
  spec.feature_angle_deg = options.has_feature_angle_deg() ? options.feature_angle_deg() : 45.0;
  if (!(spec.feature_angle_deg >= 0 && spec.feature_angle_deg <= 180)) {
    return absl::InvalidArgumentError(absl::StrCat("header.options.feature_angle_deg is ", options.feature_angle_deg(),
                                                   "; it must be 0 to 180"));
  }
  spec.hausd = options.hausd();
  if (!(spec.hausd >= 0) || !std::isfinite(spec.hausd)) {
    return absl::InvalidArgumentError(
        absl::StrCat("header.options.hausd is ", options.hausd(), "; it must be a finite distance >= 0"));
  }
  if (options.has_smoothing() && !options.smoothing()) {
    return absl::UnimplementedError("header.options.smoothing: the core always smooths; it cannot be switched off");
  }
  spec.max_chunk_bytes = options.max_chunk_bytes() == 0 ? wire::kDefaultChunkBytes : options.max_chunk_bytes();
  spec.max_chunk_bytes = std::clamp(spec.max_chunk_bytes, wire::kMinChunkBytes, max_message_bytes);
  if (header.has_size_field()) {
    if (header.has_region()) {
      return absl::InvalidArgumentError("header.region and header.size_field are exclusive: give one of them");
    }
    absl::StatusOr<core::SizeField> field = wire::SizeFieldFromProto(header.size_field(), spec.cell_type);
    if (!field.ok()) return field.status();
    if (const std::optional<int32_t> id = field->threshold.side_set_id; id.has_value()) {
      const auto& sides = spec.sets.side_sets;
      if (std::none_of(sides.begin(), sides.end(), [&](const core::SideSet& s) { return s.id == *id; })) {
        return absl::InvalidArgumentError(absl::StrCat("header.size_field.threshold.side_set_id ", *id,
                                                       " names no side set of header.mesh.sets"));
      }
    }
    spec.size_field = std::make_shared<core::SizeField>(*std::move(field));
    spec.target_size_count = wire::TargetSizeCount(header.size_field(), spec.node_count, spec.cell_count);
  } else if (header.has_region() || !spec.dry_run) {
    absl::StatusOr<core::Region> region = wire::RegionFromProto(header.region(), spec.cell_count);
    if (!region.ok()) return region.status();
    spec.region = *std::move(region);
  }
  if (header.has_piece()) {
    const v1::MeshPiece& piece = header.piece();
    if (header.has_size_field()) {
      return absl::InvalidArgumentError("header.piece and header.size_field are exclusive: a piece has a region");
    }
    if (!(std::abs(piece.input_min_scaled_jacobian()) <= 1)) {
      return absl::InvalidArgumentError(absl::StrCat("header.piece.input_min_scaled_jacobian is ",
                                                     piece.input_min_scaled_jacobian(), "; it must be in [-1, 1]"));
    }
    CoarsenSpec::Piece out{.frozen_nodes = {piece.frozen_nodes().begin(), piece.frozen_nodes().end()},
                           .frozen_cells = {piece.frozen_cells().begin(), piece.frozen_cells().end()},
                           .input_min_quality = piece.input_min_scaled_jacobian()};
    for (size_t i = 0; i < out.frozen_nodes.size(); ++i) {
      if (out.frozen_nodes[i] >= spec.node_count) {
        return absl::InvalidArgumentError(absl::StrCat("header.piece.frozen_nodes[", i, "] is ", out.frozen_nodes[i],
                                                       "; the mesh has ", spec.node_count, " nodes"));
      }
    }
    for (size_t i = 0; i < out.frozen_cells.size(); ++i) {
      if (out.frozen_cells[i] >= spec.cell_count) {
        return absl::InvalidArgumentError(absl::StrCat("header.piece.frozen_cells[", i, "] is ", out.frozen_cells[i],
                                                       "; the mesh has ", spec.cell_count, " cells"));
      }
    }
    spec.piece = std::move(out);
  }
  return spec;
}

absl::Status RequestAssembler::Add(const v1::CoarsenRequest& request) {
  switch (request.payload_case()) {
    case v1::CoarsenRequest::kHeader: {
      if (spec_.has_value()) return absl::InvalidArgumentError("a second header arrived; send exactly one, first");
      const v1::CoarsenHeader& header = request.header();
      absl::Status mesh = mesh_.Start(
          header.mesh(), -1,
          wire::TargetSizeCount(header.size_field(), header.mesh().node_count(), header.mesh().cell_count()));
      if (!mesh.ok()) return mesh;
      absl::StatusOr<CoarsenSpec> spec = SpecFromHeader(request.header(), max_message_bytes_);
      if (!spec.ok()) return spec.status();
      spec_ = *std::move(spec);
      return absl::OkStatus();
    }
    case v1::CoarsenRequest::kChunk:
      if (!spec_.has_value()) return absl::InvalidArgumentError("a mesh chunk arrived before the header");
      return mesh_.Add(request.chunk());
    case v1::CoarsenRequest::PAYLOAD_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError("a request message carries neither a header nor a chunk");
}

absl::StatusOr<core::Mesh> RequestAssembler::Finish() {
  if (!spec_.has_value()) return absl::InvalidArgumentError("truncated stream: it ended before the header");
  absl::StatusOr<core::Mesh> mesh = mesh_.Take();
  if (!mesh.ok()) return mesh;
  spec_->fields = mesh_.TakeFields();
  for (const core::Field& f : spec_->fields) {
    if (absl::Status s = core::CheckField(f, mesh->nverts(), mesh->ncells()); !s.ok()) return s;
  }
  if (spec_->target_size_count == 0) return mesh;
  std::vector<double> sizes = mesh_.TakeTargetSizes();
  if (absl::Status s = wire::CheckTargetSizes(sizes); !s.ok()) return s;
  spec_->size_field->values = std::move(sizes);
  return mesh;
}

}  // namespace meshadapt::server
