// SPDX-License-Identifier: Apache-2.0
#include "clients/cli/render/color_map.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace meshadapt::render {
namespace {

constexpr std::array<Rgb, 6> kRdYlBu = {{{0.843, 0.188, 0.153},
                                         {0.988, 0.553, 0.349},
                                         {0.996, 0.878, 0.565},
                                         {0.878, 0.953, 0.973},
                                         {0.569, 0.749, 0.859},
                                         {0.271, 0.459, 0.706}}};

constexpr std::array<Rgb, 10> kTableau10 = {{{0.122, 0.467, 0.706},
                                             {1.000, 0.498, 0.055},
                                             {0.173, 0.627, 0.173},
                                             {0.839, 0.153, 0.157},
                                             {0.580, 0.404, 0.741},
                                             {0.549, 0.337, 0.294},
                                             {0.890, 0.467, 0.761},
                                             {0.498, 0.498, 0.498},
                                             {0.737, 0.741, 0.133},
                                             {0.090, 0.745, 0.812}}};

}  // namespace

Rgb QualityColor(double t) {
  if (!(t >= 0)) t = 0;  // NaN too
  t = std::min(t, 1.0);
  const double x = t * (kRdYlBu.size() - 1);
  const size_t i = std::min(static_cast<size_t>(x), kRdYlBu.size() - 2);
  const double f = x - static_cast<double>(i);
  const Rgb& a = kRdYlBu[i];
  const Rgb& b = kRdYlBu[i + 1];
  return {a.r + f * (b.r - a.r), a.g + f * (b.g - a.g), a.b + f * (b.b - a.b)};
}

Rgb CategoryColor(int i) {
  const int n = static_cast<int>(kTableau10.size());
  return kTableau10[((i % n) + n) % n];
}

Rgb Shade(const Rgb& c, double factor) {
  auto s = [factor](double x) { return std::clamp(x * factor, 0.0, 1.0); };
  return {s(c.r), s(c.g), s(c.b)};
}

}  // namespace meshadapt::render
