// SPDX-License-Identifier: Apache-2.0
#include "server/proto_convert.h"

#include <algorithm>
#include <utility>

#include "absl/strings/str_cat.h"
#include "server/server_options.h"

namespace meshadapt::server {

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
  const v1::CoarsenOptions& options = header.options();
  spec.dry_run = options.dry_run();
  spec.levels = options.levels() == 0 ? 1 : options.levels();
  if (spec.levels < 1 || spec.levels > kMaxLevels) {
    return absl::InvalidArgumentError(
        absl::StrCat("header.options.levels is ", options.levels(), "; it must be 1 to ", kMaxLevels));
  }
  if (options.has_smoothing() && !options.smoothing()) {
    return absl::UnimplementedError("header.options.smoothing: the core always smooths; it cannot be switched off");
  }
  spec.max_chunk_bytes = options.max_chunk_bytes() == 0 ? wire::kDefaultChunkBytes : options.max_chunk_bytes();
  spec.max_chunk_bytes = std::clamp(spec.max_chunk_bytes, wire::kMinChunkBytes, max_message_bytes);
  if (header.has_region() || !spec.dry_run) {
    absl::StatusOr<core::Region> region = wire::RegionFromProto(header.region(), spec.cell_count);
    if (!region.ok()) return region.status();
    spec.region = *std::move(region);
  }
  return spec;
}

absl::Status RequestAssembler::Add(const v1::CoarsenRequest& request) {
  switch (request.payload_case()) {
    case v1::CoarsenRequest::kHeader: {
      if (spec_.has_value()) return absl::InvalidArgumentError("a second header arrived; send exactly one, first");
      absl::Status mesh = mesh_.Start(request.header().mesh());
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
  return mesh_.Take();
}

}  // namespace meshadapt::server
