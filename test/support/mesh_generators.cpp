#include <string>

#include "support/mesh_generators.h"

#include "cutflow/core/errors.h"

#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <unordered_map>
#include <vector>

namespace cutflow::test {

namespace {

constexpr double kPi = 3.14159265358979323846;

TriangleMesh from_lists(const std::vector<Eigen::Vector3d>& verts,
                        const std::vector<Eigen::Vector3i>& faces) {
  TriangleMesh tm;
  tm.V.resize(static_cast<Eigen::Index>(verts.size()), 3);
  for (size_t i = 0; i < verts.size(); ++i) tm.V.row(static_cast<Eigen::Index>(i)) = verts[i];
  tm.F.resize(static_cast<Eigen::Index>(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) tm.F.row(static_cast<Eigen::Index>(i)) = faces[i];
  return tm;
}

}  // namespace

// === icosphere ================================================================================

TriangleMesh icosphere(int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> V = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& v : V) v.normalize();
  // Outward-oriented (counter-clockwise seen from outside) icosahedron faces.
  std::vector<Eigen::Vector3i> F = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int level = 0; level < levels; ++level) {
    // Each edge gets one midpoint, shared by its two faces (key: sorted vertex pair).
    std::unordered_map<std::uint64_t, int> midpoint;
    auto mid = [&](int a, int b) {
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
                                static_cast<std::uint64_t>(std::max(a, b));
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      V.push_back((V[a] + V[b]).normalized());
      const int id = static_cast<int>(V.size()) - 1;
      midpoint.emplace(key, id);
      return id;
    };
    std::vector<Eigen::Vector3i> F2;
    F2.reserve(F.size() * 4);
    for (const auto& f : F) {
      const int a = mid(f[0], f[1]), b = mid(f[1], f[2]), c = mid(f[2], f[0]);
      F2.push_back({f[0], a, c});
      F2.push_back({f[1], b, a});
      F2.push_back({f[2], c, b});
      F2.push_back({a, b, c});
    }
    F.swap(F2);
  }
  return from_lists(V, F);
}

// === midpoint subdivision =======================================================================

TriangleMesh midpoint_subdivided(TriangleMesh tm, int levels) {
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> mid;
    std::vector<Eigen::RowVector3d> V;
    for (int v = 0; v < tm.num_vertices(); ++v) V.push_back(tm.V.row(v));
    auto at = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      const auto [it, fresh] = mid.emplace(key, static_cast<int>(V.size()));
      if (fresh) V.push_back(0.5 * (tm.V.row(a) + tm.V.row(b)));
      return it->second;
    };
    Eigen::MatrixX3i F(4 * tm.num_faces(), 3);
    for (int f = 0; f < tm.num_faces(); ++f) {
      const int a = tm.F(f, 0), b = tm.F(f, 1), c = tm.F(f, 2);
      const int ab = at(a, b), bc = at(b, c), ca = at(c, a);
      F.row(4 * f) << a, ab, ca;
      F.row(4 * f + 1) << ab, b, bc;
      F.row(4 * f + 2) << ca, bc, c;
      F.row(4 * f + 3) << ab, bc, ca;
    }
    tm.V.resize(static_cast<Eigen::Index>(V.size()), 3);
    for (size_t v = 0; v < V.size(); ++v) tm.V.row(static_cast<Eigen::Index>(v)) = V[v];
    tm.F = F;
  }
  return tm;
}

// === flat disk ================================================================================

TriangleMesh flat_disk(int rings) {
  if (rings < 1) rings = 1;
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  V.push_back({0, 0, 0});
  std::vector<int> ring_start(rings + 1, 0);
  for (int k = 1; k <= rings; ++k) {
    ring_start[k] = static_cast<int>(V.size());
    const int n = 6 * k;
    // The last ring uses radius exactly 1 so that cos²+sin² = 1 up to rounding.
    const double r = (k == rings) ? 1.0 : static_cast<double>(k) / rings;
    for (int j = 0; j < n; ++j) {
      const double a = 2.0 * kPi * j / n;
      V.push_back({r * std::cos(a), r * std::sin(a), 0.0});
    }
  }
  // Ring 1: a fan around the centre.
  for (int j = 0; j < 6; ++j) F.push_back({0, ring_start[1] + j, ring_start[1] + (j + 1) % 6});
  // Rings k−1 → k: zip the two rings together by angle; every triangle is counter-clockwise
  // because both rings are walked in increasing angle. On a tie (radially aligned vertices at
  // the sector boundaries; the quotients are then bitwise equal) the inner ring advances first,
  // which avoids a 30-30-120 triangle there.
  for (int k = 2; k <= rings; ++k) {
    const int n_in = 6 * (k - 1), n_out = 6 * k;
    auto in_id = [&](int i) { return ring_start[k - 1] + i % n_in; };
    auto out_id = [&](int j) { return ring_start[k] + j % n_out; };
    int i = 0, j = 0;
    while (i < n_in || j < n_out) {
      const double next_in = (i < n_in) ? static_cast<double>(i + 1) / n_in : 2.0;
      const double next_out = (j < n_out) ? static_cast<double>(j + 1) / n_out : 2.0;
      if (next_out < next_in) {
        F.push_back({in_id(i), out_id(j), out_id(j + 1)});
        ++j;
      } else {
        F.push_back({in_id(i), out_id(j), in_id(i + 1)});
        ++i;
      }
    }
  }
  return from_lists(V, F);
}

// === platonic solids ==========================================================================

TriangleMesh tetrahedron() {
  std::vector<Eigen::Vector3d> V = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  std::vector<Eigen::Vector3i> F = {{0, 1, 2}, {0, 3, 1}, {0, 2, 3}, {1, 3, 2}};
  return from_lists(V, F);
}

TriangleMesh octahedron() {
  std::vector<Eigen::Vector3d> V = {{1, 0, 0},  {-1, 0, 0}, {0, 1, 0},
                                    {0, -1, 0}, {0, 0, 1},  {0, 0, -1}};
  std::vector<Eigen::Vector3i> F = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                    {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  return from_lists(V, F);
}

// === torus and cylinder =======================================================================

TriangleMesh torus(double R, double r, int n, int m) {
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  for (int i = 0; i < n; ++i) {
    const double u = 2.0 * kPi * i / n;
    for (int j = 0; j < m; ++j) {
      const double v = 2.0 * kPi * j / m;
      V.push_back({(R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                   r * std::sin(v)});
    }
  }
  auto id = [&](int i, int j) { return (i % n) * m + (j % m); };
  // Orientation: (∂/∂u × ∂/∂v) points outward, so (i,j) → (i+1,j) → (i+1,j+1) is CCW outside.
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      F.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      F.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return from_lists(V, F);
}

TriangleMesh open_cylinder(double h, int n, int m) {
  std::vector<Eigen::Vector3d> V;
  std::vector<Eigen::Vector3i> F;
  for (int j = 0; j <= m; ++j)
    for (int i = 0; i < n; ++i) {
      const double a = 2.0 * kPi * i / n;
      V.push_back({std::cos(a), std::sin(a), h * j / m});
    }
  auto id = [&](int i, int j) { return j * n + (i % n); };
  // Outward normals: around (+angle) × up (+z) points outward.
  for (int j = 0; j < m; ++j)
    for (int i = 0; i < n; ++i) {
      F.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      F.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  return from_lists(V, F);
}

// === output ===================================================================================

void write_off(const TriangleMesh& tm, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw IoError("write_off: cannot open '" + path + "' for writing");
  out.precision(17);
  out << "OFF\n" << tm.num_vertices() << ' ' << tm.num_faces() << " 0\n";
  for (int i = 0; i < tm.num_vertices(); ++i)
    out << tm.V(i, 0) << ' ' << tm.V(i, 1) << ' ' << tm.V(i, 2) << '\n';
  for (int f = 0; f < tm.num_faces(); ++f)
    out << "3 " << tm.F(f, 0) << ' ' << tm.F(f, 1) << ' ' << tm.F(f, 2) << '\n';
  if (!out) throw IoError("write_off: failed writing '" + path + "'");
}

Eigen::MatrixXd three_sectors(const TriangleMesh& tm) {
  Eigen::MatrixXd phi(tm.num_vertices(), 3);
  for (int k = 0; k < 3; ++k) {
    const double a = 2.0 * kPi * k / 3.0 + 0.1;
    const Eigen::Vector3d d(std::cos(a), std::sin(a), 0.0), c(0.05, 0.03, 0.0);
    for (int v = 0; v < tm.num_vertices(); ++v) phi(v, k) = -d.dot(tm.V.row(v).transpose() - c);
  }
  return phi;
}

Eigen::MatrixXd wavy_columns(int n, int cols) {
  Eigen::MatrixXd b(n, cols);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < cols; ++j) b(i, j) = std::sin(0.37 * i + 1.3 * j) + 0.1 * j;
  return b;
}

TriangleMesh rolled_sheet(int nt) {
  return grid_mesh(nt, 8, [](double t, double z) {
    const double th = 3 * M_PI * t, r = 1 + 0.15 * th;
    return Eigen::Vector3d(r * std::cos(th), r * std::sin(th), 1.5 * z);
  });
}

}  // namespace cutflow::test
