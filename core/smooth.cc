// SPDX-License-Identifier: Apache-2.0
#include "core/smooth.h"

namespace meshadapt::core {

SmoothStats Smooth(Mesh*, absl::Span<const uint8_t>, const SmoothOptions&) { return {}; }

}  // namespace meshadapt::core
