#pragma once
/// \file redistance.h
/// \brief Geodesic distance by fast marching on a triangle mesh (Kimmel & Sethian 1998), used
/// to turn an advected level set back into a signed distance function (paper Sec. 6.4).

#include "cutflow/geometry/triangle_mesh.h"

#include <limits>
#include <memory>
#include <vector>

namespace cutflow {

struct FastMarchingOptions {
  /// Stop marching beyond this distance (in mesh units); vertices farther keep +inf in the
  /// result. infinity = march everywhere.
  double max_distance = std::numeric_limits<double>::infinity();
};

/// \brief Unsigned geodesic distance from seed vertices with given initial distances.
/// \param seeds vertex indices whose distance is fixed (a vertex listed twice takes the smaller
///        value)
/// \param seed_values their distances (≥ 0)
/// \returns #V distances; +inf at vertices not reached (other components, beyond max_distance).
/// \pre every face index is in [0, #V); seeds.size() == seed_values.size(); each seed index is
///      in [0, #V) and each seed value is finite and ≥ 0.
/// \throws InvalidInputError if a precondition fails.
/// \note Triangle updates use the planar wavefront through two known corners when the update
///       direction lies inside the triangle, and edge (Dijkstra) updates otherwise, so obtuse
///       triangles never produce a value below the true distance along the mesh. On a flat mesh
///       whose triangles are acute, the distance from a straight line (seeded exactly) is
///       reproduced to round-off; on curved meshes the error is first order in edge length.
///       Degenerate faces (zero area, zero-length edges) only contribute edge updates.
///       Cost O(n log n): indexed heap, per-corner face geometry built once per call.
Eigen::VectorXd fast_marching_distance(const TriangleMesh& tm, const std::vector<int>& seeds,
                                       const std::vector<double>& seed_values,
                                       const FastMarchingOptions& options = {});

/// \brief Redistances a two-region level set φ (negative on one side): vertices adjacent to the
/// zero crossing (an endpoint of an edge whose ends differ in sign class, φ < 0 vs φ ≥ 0) keep
/// their value; every other vertex gets ±(geodesic distance), with its own sign kept.
/// Vertices in components without any crossing keep their value.
/// \param phi #V level-set values
/// \returns #V values: φ at cut-adjacent vertices and in uncut components; elsewhere
///          sign(φ)·d, with d the fast-marching distance seeded with |φ| at the cut-adjacent
///          vertices (paper Sec. 6.4). Vertices of a cut component beyond
///          options.max_distance get sign(φ)·max_distance (a narrow band).
/// \pre phi.size() == #V, phi finite; face indices in [0, #V).
/// \throws InvalidInputError if a precondition fails.
/// \note Sign convention: side 0 is φ < 0, side 1 is φ ≥ 0 (so φ = 0 counts as positive).
///       The output is deterministic (heap ties are broken by vertex index).
Eigen::VectorXd redistance(const TriangleMesh& tm, const Eigen::VectorXd& phi,
                           const FastMarchingOptions& options = {});

/// \brief fast_marching_distance() and redistance() for many calls on one mesh (the flows
/// redistance every iteration, N columns each): the per-corner face geometry (about 200 bytes
/// per face) and the components are built once, and the work arrays are reused, so a call with
/// a finite max_distance costs O(#F) for the crossing scan plus the marching in the band.
/// Results are identical to the one-shot functions. Safe to call from several threads at once.
class Redistancer {
 public:
  /// \param tm kept by reference: must outlive the Redistancer and not change
  /// \throws InvalidInputError if a face index is out of range.
  explicit Redistancer(const TriangleMesh& tm);
  Eigen::VectorXd distance(const std::vector<int>& seeds, const std::vector<double>& seed_values,
                           const FastMarchingOptions& options = {}) const;
  Eigen::VectorXd redistance(const Eigen::VectorXd& phi,
                             const FastMarchingOptions& options = {}) const;
  /// \brief redistance() of every column k of `phi` with columns[k] != 0 (others copied), the
  /// columns spread over the machine's cores; the result does not depend on the thread count.
  Eigen::MatrixXd redistance_columns(const Eigen::MatrixXd& phi, const std::vector<char>& columns,
                                     const FastMarchingOptions& options = {}) const;

 private:
  struct Adjacency;
  const TriangleMesh& tm_;
  std::shared_ptr<const Adjacency> adjacency_;
};

}  // namespace cutflow
