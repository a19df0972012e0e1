// SPDX-License-Identifier: Apache-2.0
// The refine and adapt operations of meshadapt.v1 (CoarsenHeader.operation) <-> core::Refine / core::Adapt:
// their diagnostics in the shared v1::CoarsenDiagnostics (common counts) plus its refine / adapt messages.
#ifndef MESHADAPT_PROTO_WIRE_REFINE_WIRE_H_
#define MESHADAPT_PROTO_WIRE_REFINE_WIRE_H_

#include "core/adapt.h"
#include "core/coarsen.h"
#include "core/refine.h"
#include "meshadapt/v1/meshadapt.pb.h"

namespace meshadapt::wire {

namespace v1 = ::meshadapt::v1;

// What a refinement or an adaptation reports in the fields the coarsening's diagnostics share (counts,
// quality, sets, notes, timing; adapt: size_fit is the fit after). Quality the core does not report
// (adapt's input quality and mean after) is left for the caller to fill.
core::CoarsenDiagnostics CommonDiagnostics(const core::RefineDiagnostics& d);
core::CoarsenDiagnostics CommonDiagnostics(const core::AdaptDiagnostics& d);

// core <-> v1, field for field; the FromProto side fills what the message carries (the common fields come
// from DiagnosticsFromProto of the enclosing CoarsenDiagnostics).
void RefineDiagnosticsToProto(const core::RefineDiagnostics& d, v1::RefineDiagnostics* out);
void AdaptDiagnosticsToProto(const core::AdaptDiagnostics& d, v1::AdaptDiagnostics* out);
core::RefineDiagnostics RefineDiagnosticsFromProto(const v1::CoarsenDiagnostics& p);
core::AdaptDiagnostics AdaptDiagnosticsFromProto(const v1::CoarsenDiagnostics& p);

}  // namespace meshadapt::wire

#endif  // MESHADAPT_PROTO_WIRE_REFINE_WIRE_H_
