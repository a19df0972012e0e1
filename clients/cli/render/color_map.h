// SPDX-License-Identifier: Apache-2.0
// Colours of `meshadapt render`: a continuous map for quality, a palette for categories (blocks, coarsened).
#ifndef MESHADAPT_CLIENTS_CLI_RENDER_COLOR_MAP_H_
#define MESHADAPT_CLIENTS_CLI_RENDER_COLOR_MAP_H_

namespace meshadapt::render {

struct Rgb {
  double r = 0, g = 0, b = 0;  // each in [0, 1]
  bool operator==(const Rgb&) const = default;
};

// ColorBrewer's RdYlBu, red at 0 (poor cells) to blue at 1 (good ones); t is clamped to [0, 1].
Rgb QualityColor(double t);

// The i-th colour of a 10-colour qualitative palette (Tableau 10), repeating after 10.
Rgb CategoryColor(int i);

// Unchanged and coarsened cells (`--color coarsened`).
inline constexpr Rgb kUnchangedColor = {0.82, 0.84, 0.87};
inline constexpr Rgb kCoarsenedColor = {0.95, 0.50, 0.10};

// Scales a colour's brightness by `factor` (flat shading), keeping it in [0, 1].
Rgb Shade(const Rgb& c, double factor);

}  // namespace meshadapt::render

#endif  // MESHADAPT_CLIENTS_CLI_RENDER_COLOR_MAP_H_
