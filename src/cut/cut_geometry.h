#pragma once
// Internal helpers shared by the two- and N-region cut extractions.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace cutflow::internal {

// Key of the undirected edge {a, b}: both faces of an edge must find the same crossing.
inline std::uint64_t edge_key(int a, int b) {
  const auto lo = static_cast<std::uint64_t>(std::min(a, b));
  const auto hi = static_cast<std::uint64_t>(std::max(a, b));
  return (lo << 32) | hi;
}

// Smallest interior angle of triangle (a, b, c); atan2 stays accurate for tiny and wide angles.
inline double min_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                        const Eigen::Vector3d& c) {
  auto angle = [](const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
    const Eigen::Vector3d e1 = u - o, e2 = v - o;
    return std::atan2(e1.cross(e2).norm(), e1.dot(e2));
  };
  return std::min({angle(a, b, c), angle(b, c, a), angle(c, a, b)});
}

// Total length of segments (pairs of row indices into V).
inline double segments_length(const Eigen::MatrixX3d& V,
                              const std::vector<std::array<int, 2>>& segments) {
  double total = 0.0;
  for (const auto& s : segments) total += (V.row(s[1]) - V.row(s[0])).norm();
  return total;
}

}  // namespace cutflow::internal
