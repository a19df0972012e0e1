// SPDX-License-Identifier: Apache-2.0
#include "tests/testing/mesh_builders.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <random>
#include <utility>

#include "core/adjacency.h"
#include "core/reference_cell.h"

namespace meshadapt::testing {

using core::Id;
using core::Mesh;

Mesh QuadGrid(int nx, int ny, double h) {
  Mesh m;
  m.cell_type = core::CellType::kQuad4;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) m.coords.insert(m.coords.end(), {i * h, j * h, 0.0});
  }
  auto v = [nx](int i, int j) { return static_cast<Id>(i + (nx + 1) * j); };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i)
      m.cell2verts.insert(m.cell2verts.end(), {v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)});
  }
  m.cell_blocks.assign(static_cast<size_t>(nx) * ny, 1);
  return m;
}

Mesh HexGrid(int nx, int ny, int nz, double h) {
  Mesh m = HexFromVoxels(nx, ny, nz, std::vector<uint8_t>(static_cast<size_t>(nx) * ny * nz, 1));
  for (double& x : m.coords) x *= h;
  return m;
}

Mesh QuadtreeQuad(int periods, int coarse_rows, int fine_rows) {
  // Nodes keyed by twice their coordinates, nodes keyed by twice their coordinates (every node sits on a half-integer
  // grid).
  std::map<std::pair<int, int>, Id> key2node;
  std::vector<std::array<double, 2>> xy;
  auto node = [&](double x, double y) {
    const std::pair<int, int> key{static_cast<int>(std::lround(2 * x)), static_cast<int>(std::lround(2 * y))};
    const auto [it, inserted] = key2node.try_emplace(key, static_cast<Id>(xy.size()));
    if (inserted) xy.push_back({x, y});
    return it->second;
  };
  std::vector<std::array<Id, 4>> quads;  // counter-clockwise
  auto quad = [&](std::array<double, 8> p) {
    quads.push_back({node(p[0], p[1]), node(p[2], p[3]), node(p[4], p[5]), node(p[6], p[7])});
  };
  const int width = 4 * periods;
  for (int j = 0; j < coarse_rows; ++j) {
    for (int i = 0; i < width; i += 2) {
      const double x = i, y = 2.0 * j;
      quad({x, y, x + 2, y, x + 2, y + 2, x, y + 2});
    }
  }
  const double y0 = 2.0 * coarse_rows, y1 = y0 + 1, y2 = y0 + 2;
  for (int p = 0; p < periods; ++p) {
    const double x = 4.0 * p;
    // Bottom nodes x, x + 2, x + 4; inner nodes P, M, Q at mid height; top nodes x .. x + 4.
    quad({x, y0, x + 2, y0, x + 2, y1, x + 1, y1});      // bottom left
    quad({x + 2, y0, x + 4, y0, x + 3, y1, x + 2, y1});  // bottom right
    quad({x, y0, x + 1, y1, x + 1, y2, x, y2});          // left
    quad({x + 1, y1, x + 2, y1, x + 2, y2, x + 1, y2});  // top, second column
    quad({x + 2, y1, x + 3, y1, x + 3, y2, x + 2, y2});  // top, third column
    quad({x + 3, y1, x + 4, y0, x + 4, y2, x + 3, y2});  // right
  }
  for (int j = 0; j < fine_rows; ++j) {
    for (int i = 0; i < width; ++i) {
      const double x = i, y = y2 + j;
      quad({x, y, x + 1, y, x + 1, y + 1, x, y + 1});
    }
  }
  Mesh m;
  m.cell_type = core::CellType::kQuad4;
  for (const auto& p : xy) m.coords.insert(m.coords.end(), {p[0], p[1], 0.0});
  for (const auto& q : quads) m.cell2verts.insert(m.cell2verts.end(), q.begin(), q.end());
  m.cell_blocks.assign(quads.size(), 1);
  return m;
}

Mesh ExtrudedQuadtreeHex(int periods, int coarse_rows, int fine_rows, int layers) {
  const Mesh base = QuadtreeQuad(periods, coarse_rows, fine_rows);
  Mesh m;
  m.cell_type = core::CellType::kHex8;
  const Id n2 = base.nverts();
  for (int k = 0; k <= layers; ++k) {
    for (Id v = 0; v < n2; ++v) {
      m.coords.insert(m.coords.end(), {base.coords[3 * v], base.coords[3 * v + 1], static_cast<double>(k)});
    }
  }
  for (int k = 0; k < layers; ++k) {
    for (Id c = 0; c < base.ncells(); ++c) {
      for (int top = 0; top < 2; ++top) {
        for (int i = 0; i < 4; ++i) m.cell2verts.push_back(base.cell(c)[i] + (k + top) * n2);
      }
    }
  }
  m.cell_blocks.assign(m.cell2verts.size() / 8, 1);
  return m;
}

Mesh OctreeTransitionHex(int px, int py, int coarse_layers, int fine_layers) {
  Mesh m;
  m.cell_type = core::CellType::kHex8;
  std::map<std::array<int, 3>, Id> key2node;  // twice the coordinates
  auto node = [&](const std::array<double, 3>& x) {
    const std::array<int, 3> key = {static_cast<int>(std::lround(2 * x[0])), static_cast<int>(std::lround(2 * x[1])),
                                    static_cast<int>(std::lround(2 * x[2]))};
    const auto [it, inserted] = key2node.try_emplace(key, static_cast<Id>(m.coords.size() / 3));
    if (inserted) m.coords.insert(m.coords.end(), x.begin(), x.end());
    return it->second;
  };
  // A hex from its eight corners, bottom and top swapped if it came out left-handed.
  auto hex = [&](std::array<std::array<double, 3>, 8> p) {
    double a[3], b[3], c[3];
    for (int k = 0; k < 3; ++k) {
      a[k] = p[1][k] - p[0][k];
      b[k] = p[3][k] - p[0][k];
      c[k] = p[4][k] - p[0][k];
    }
    const double vol =
        (a[1] * b[2] - a[2] * b[1]) * c[0] + (a[2] * b[0] - a[0] * b[2]) * c[1] + (a[0] * b[1] - a[1] * b[0]) * c[2];
    if (vol < 0) {
      for (int i = 0; i < 4; ++i) std::swap(p[i], p[i + 4]);
    }
    for (const auto& x : p) m.cell2verts.push_back(node(x));
  };
  auto box = [&](double x0, double y0, double z0, double dx, double dy, double dz) {
    hex({{{x0, y0, z0},
          {x0 + dx, y0, z0},
          {x0 + dx, y0 + dy, z0},
          {x0, y0 + dy, z0},
          {x0, y0, z0 + dz},
          {x0 + dx, y0, z0 + dz},
          {x0 + dx, y0 + dy, z0 + dz},
          {x0, y0 + dy, z0 + dz}}});
  };
  // The 2D template on [0, 4] x [0, 2] (u along the refined axis, w up): two edges below, four above.
  static constexpr double kTemplate[6][8] = {{0, 0, 2, 0, 2, 1, 1, 1}, {2, 0, 4, 0, 3, 1, 2, 1},
                                             {0, 0, 1, 1, 1, 2, 0, 2}, {1, 1, 2, 1, 2, 2, 1, 2},
                                             {2, 1, 3, 1, 3, 2, 2, 2}, {3, 1, 4, 0, 4, 2, 3, 2}};
  const double wx = 4.0 * px, wy = 4.0 * py;
  for (int k = 0; k < coarse_layers; ++k) {
    for (double y = 0; y < wy; y += 2) {
      for (double x = 0; x < wx; x += 2) box(x, y, 2.0 * k, 2, 2, 2);
    }
  }
  const double za = 2.0 * coarse_layers, zb = za + 2, zf = zb + 2;
  // Refining x: the template in x-z, over y cells of 2; then y: in y-z, over x cells of 1.
  for (int refine_y = 0; refine_y < 2; ++refine_y) {
    const double z0 = refine_y ? zb : za, along = refine_y ? wy : wx, across = refine_y ? wx : wy;
    const double step = refine_y ? 1 : 2;
    for (double t = 0; t < across; t += step) {
      for (double u0 = 0; u0 < along; u0 += 4) {
        for (const auto& q : kTemplate) {
          std::array<std::array<double, 3>, 8> p;
          for (int i = 0; i < 4; ++i) {
            const double u = u0 + q[2 * i], w = z0 + q[2 * i + 1];
            p[i] = refine_y ? std::array<double, 3>{t, u, w} : std::array<double, 3>{u, t, w};
            p[i + 4] = refine_y ? std::array<double, 3>{t + step, u, w} : std::array<double, 3>{u, t + step, w};
          }
          hex(p);
        }
      }
    }
  }
  for (int k = 0; k < fine_layers; ++k) {
    for (double y = 0; y < wy; ++y) {
      for (double x = 0; x < wx; ++x) box(x, y, zf + k, 1, 1, 1);
    }
  }
  m.cell_blocks.assign(m.cell2verts.size() / 8, 1);
  return m;
}

Mesh HexFromVoxels(int nx, int ny, int nz, const std::vector<uint8_t>& mask) {
  Mesh m;
  m.cell_type = core::CellType::kHex8;
  const int64_t nv = static_cast<int64_t>(nx + 1) * (ny + 1) * (nz + 1);
  auto v = [nx, ny](int i, int j, int k) { return static_cast<Id>(i + (nx + 1) * (j + (ny + 1) * k)); };
  std::vector<Id> grid2vert(nv, core::kNone);
  std::vector<Id> raw;
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < ny; ++j) {
      for (int i = 0; i < nx; ++i) {
        if (!mask[i + static_cast<size_t>(nx) * (j + static_cast<size_t>(ny) * k)]) continue;
        raw.insert(raw.end(), {v(i, j, k), v(i + 1, j, k), v(i + 1, j + 1, k), v(i, j + 1, k), v(i, j, k + 1),
                               v(i + 1, j, k + 1), v(i + 1, j + 1, k + 1), v(i, j + 1, k + 1)});
      }
    }
  }
  for (Id g : raw) grid2vert[g] = 0;
  Id next = 0;
  for (int k = 0; k <= nz; ++k) {
    for (int j = 0; j <= ny; ++j) {
      for (int i = 0; i <= nx; ++i) {
        Id& slot = grid2vert[v(i, j, k)];
        if (slot == core::kNone) continue;
        slot = next++;
        m.coords.insert(m.coords.end(), {double(i), double(j), double(k)});
      }
    }
  }
  m.cell2verts.reserve(raw.size());
  for (Id g : raw) m.cell2verts.push_back(grid2vert[g]);
  m.cell_blocks.assign(m.cell2verts.size() / 8, 1);
  return m;
}

Mesh Perturb(const Mesh& mesh, double amplitude, uint64_t seed) {
  Mesh out = mesh;
  std::vector<Id> facet2opp = core::BuildFacetAdjacency(mesh).value();
  std::vector<uint8_t> on_boundary(mesh.nverts(), 0);
  const int nfv = core::VertsPerFacet(mesh.cell_type);
  Id fv[4];
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != core::kNone) continue;
    core::FacetVerts(mesh, f, fv);
    for (int i = 0; i < nfv; ++i) on_boundary[fv[i]] = 1;
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> d(-amplitude, amplitude);
  const int dims = core::Dim(mesh.cell_type);
  for (Id v = 0; v < mesh.nverts(); ++v) {
    for (int k = 0; k < dims; ++k) {
      const double delta = d(rng);  // drawn for every vertex so results do not depend on the boundary
      if (!on_boundary[v]) out.coords[3 * v + k] += delta;
    }
  }
  return out;
}

Mesh QuadRing(int nr, int nt, double r0, double r1) {
  Mesh m;
  m.cell_type = core::CellType::kQuad4;
  for (int j = 0; j < nt; ++j) {
    const double t = 2 * std::numbers::pi * j / nt;
    for (int i = 0; i <= nr; ++i) {
      const double r = r0 + (r1 - r0) * i / nr;
      m.coords.insert(m.coords.end(), {r * std::cos(t), r * std::sin(t), 0.0});
    }
  }
  auto v = [nr, nt](int i, int j) { return static_cast<Id>(i + (nr + 1) * (j % nt)); };
  for (int j = 0; j < nt; ++j) {
    for (int i = 0; i < nr; ++i)
      m.cell2verts.insert(m.cell2verts.end(), {v(i, j), v(i + 1, j), v(i + 1, j + 1), v(i, j + 1)});
  }
  m.cell_blocks.assign(static_cast<size_t>(nr) * nt, 1);
  return m;
}

Mesh HexRing(int nr, int nt, int nz, double r0, double r1, double dz) {
  const Mesh ring = QuadRing(nr, nt, r0, r1);
  Mesh m;
  m.cell_type = core::CellType::kHex8;
  const Id layer = ring.nverts();
  for (int k = 0; k <= nz; ++k) {
    for (Id v = 0; v < layer; ++v) {
      m.coords.insert(m.coords.end(), {ring.coords[3 * v], ring.coords[3 * v + 1], k * dz});
    }
  }
  for (int k = 0; k < nz; ++k) {
    for (Id c = 0; c < ring.ncells(); ++c) {
      const Id* q = ring.cell(c);
      for (int s = 0; s < 2; ++s) {
        for (int i = 0; i < 4; ++i) m.cell2verts.push_back(q[i] + (k + s) * layer);
      }
    }
  }
  m.cell_blocks.assign(m.cell2verts.size() / 8, 1);
  return m;
}

Mesh PerturbBoundaryNormal(const Mesh& mesh, double amplitude, uint64_t seed) {
  Mesh out = mesh;
  std::vector<Id> facet2opp = core::BuildFacetAdjacency(mesh).value();
  std::vector<double> normal(mesh.coords.size(), 0.0);
  std::vector<uint8_t> on_boundary(mesh.nverts(), 0);
  const bool is2d = mesh.cell_type == core::CellType::kQuad4;
  auto p = [&mesh](Id v, int k) { return mesh.coords[3 * v + k]; };
  Id fv[4];
  for (Id f = 0; f < static_cast<Id>(facet2opp.size()); ++f) {
    if (facet2opp[f] != core::kNone) continue;
    core::FacetVerts(mesh, f, fv);
    double n[3] = {0, 0, 0};
    if (is2d) {  // edge a -> b with the cell on its left: outward is (dy, -dx)
      n[0] = p(fv[1], 1) - p(fv[0], 1);
      n[1] = -(p(fv[1], 0) - p(fv[0], 0));
    } else {
      const double d1[3] = {p(fv[2], 0) - p(fv[0], 0), p(fv[2], 1) - p(fv[0], 1), p(fv[2], 2) - p(fv[0], 2)};
      const double d2[3] = {p(fv[3], 0) - p(fv[1], 0), p(fv[3], 1) - p(fv[1], 1), p(fv[3], 2) - p(fv[1], 2)};
      n[0] = d1[1] * d2[2] - d1[2] * d2[1];
      n[1] = d1[2] * d2[0] - d1[0] * d2[2];
      n[2] = d1[0] * d2[1] - d1[1] * d2[0];
    }
    const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    for (int i = 0; i < core::VertsPerFacet(mesh.cell_type); ++i) {
      on_boundary[fv[i]] = 1;
      for (int k = 0; k < 3; ++k) normal[3 * fv[i] + k] += l > 0 ? n[k] / l : 0;
    }
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> d(-amplitude, amplitude);
  for (Id v = 0; v < mesh.nverts(); ++v) {
    const double delta = d(rng);
    if (!on_boundary[v]) continue;
    const double* n = normal.data() + 3 * v;
    const double l = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(l > 0)) continue;
    for (int k = 0; k < 3; ++k) out.coords[3 * v + k] += delta * n[k] / l;
  }
  return out;
}

Mesh Permute(const Mesh& mesh, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<Id> old2new_vert(mesh.nverts());
  std::iota(old2new_vert.begin(), old2new_vert.end(), 0);
  std::shuffle(old2new_vert.begin(), old2new_vert.end(), rng);
  std::vector<Id> new2old_cell(mesh.ncells());
  std::iota(new2old_cell.begin(), new2old_cell.end(), 0);
  std::shuffle(new2old_cell.begin(), new2old_cell.end(), rng);

  Mesh out;
  out.cell_type = mesh.cell_type;
  out.coords.resize(mesh.coords.size());
  for (Id v = 0; v < mesh.nverts(); ++v) {
    for (int k = 0; k < 3; ++k) out.coords[3 * old2new_vert[v] + k] = mesh.coords[3 * v + k];
  }
  const int nk = mesh.verts_per_cell();
  for (Id c : new2old_cell) {
    const Id* cell = mesh.cell(c);
    std::array<Id, 8> local{};
    for (int i = 0; i < nk; ++i) local[i] = cell[i];
    const int turn = static_cast<int>(rng() % 4);
    if (nk == 4) {
      std::rotate(local.begin(), local.begin() + turn, local.begin() + 4);
    } else {
      std::rotate(local.begin(), local.begin() + turn, local.begin() + 4);
      std::rotate(local.begin() + 4, local.begin() + 4 + turn, local.begin() + 8);
      if (rng() % 2) local = {local[4], local[7], local[6], local[5], local[0], local[3], local[2], local[1]};
    }
    for (int i = 0; i < nk; ++i) out.cell2verts.push_back(old2new_vert[local[i]]);
    out.cell_blocks.push_back(mesh.cell_blocks[c]);
  }
  return out;
}

Mesh ThreeHexesOnOneFace() {
  Mesh mesh = HexGrid(2, 1, 1);
  for (Id v : {2, 5, 8, 11}) {
    mesh.coords.insert(mesh.coords.end(), {mesh.coords[3 * v], mesh.coords[3 * v + 1], mesh.coords[3 * v + 2] + 0.5});
  }
  mesh.cell2verts.insert(mesh.cell2verts.end(), {1, 12, 13, 4, 7, 14, 15, 10});
  mesh.cell_blocks.push_back(1);
  return mesh;
}

void SplitBlocks(Mesh* mesh, double split, int32_t a, int32_t b) {
  const int nk = mesh->verts_per_cell();
  for (Id c = 0; c < mesh->ncells(); ++c) {
    double x = 0;
    for (int i = 0; i < nk; ++i) x += mesh->coords[3 * mesh->cell(c)[i]];
    mesh->cell_blocks[c] = x / nk < split ? a : b;
  }
}

double Measure(const Mesh& mesh) {
  auto p = [&mesh](Id v) { return &mesh.coords[3 * static_cast<int64_t>(v)]; };
  double total = 0;
  for (Id c = 0; c < mesh.ncells(); ++c) {
    const Id* cell = mesh.cell(c);
    if (mesh.cell_type == core::CellType::kQuad4) {
      double a = 0;
      for (int i = 0; i < 4; ++i) {
        const double* u = p(cell[i]);
        const double* w = p(cell[(i + 1) % 4]);
        a += u[0] * w[1] - u[1] * w[0];
      }
      total += 0.5 * a;
      continue;
    }
    // Divergence theorem over faces split into 4 triangles at their centroid: neighbours split a shared
    // face identically, so the sum is exact for any (even warped) conforming hex mesh with a flat boundary.
    double o[3] = {0, 0, 0};
    for (int i = 0; i < 8; ++i) {
      for (int k = 0; k < 3; ++k) o[k] += p(cell[i])[k] / 8;
    }
    for (const auto& f : core::Hex8::kFacet2Verts) {
      double fc[3] = {0, 0, 0};
      for (int i = 0; i < 4; ++i) {
        for (int k = 0; k < 3; ++k) fc[k] += p(cell[f[i]])[k] / 4;
      }
      for (int i = 0; i < 4; ++i) {
        const double* a = p(cell[f[i]]);
        const double* b = p(cell[f[(i + 1) % 4]]);
        double e[3][3];
        for (int k = 0; k < 3; ++k) {
          e[0][k] = a[k] - o[k];
          e[1][k] = b[k] - o[k];
          e[2][k] = fc[k] - o[k];
        }
        const double det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) -
                           e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                           e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
        total += det / 6.0;
      }
    }
  }
  return total;
}

}  // namespace meshadapt::testing
