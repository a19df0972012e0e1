// SPDX-License-Identifier: Apache-2.0
// Entity ids: 32-bit signed, -1 for "none" (the Omega_h / ultimaille choice; signed keeps index arithmetic
// free of sign-compare traps). Meshes larger than int32 are rejected at the edge.
#ifndef MESHADAPT_CORE_IDS_H_
#define MESHADAPT_CORE_IDS_H_

#include <cstdint>
#include <limits>

namespace meshadapt::core {

using Id = int32_t;
inline constexpr Id kNone = -1;
inline constexpr int64_t kMaxId = std::numeric_limits<Id>::max();

}  // namespace meshadapt::core

#endif  // MESHADAPT_CORE_IDS_H_
