#pragma once
/// \file symmetry.h
/// \brief Symmetric cuts (paper Sec. 7 and Figs. 2, 3, 12): φ kept invariant under a reflection
/// or a K-fold rotation of the surface.
///
/// Scanned meshes are not symmetric vertex for vertex, so the constraint goes through the map
/// "apply the isometry, then take the closest surface point" (CGAL AABB tree), with barycentric
/// interpolation there: S_j φ at vertex i is φ interpolated at the surface point closest to
/// g_j(x_i). Each step φ is replaced by the mean of φ and its images, (φ + Σ_j S_j φ)/(m + 1),
/// with the regions relabelled by the permutation each g_j induces (two regions: g_j may swap
/// the sides, φ ↦ −φ). The constraint then holds up to the interpolation error on any mesh.
///
/// Residuals are in mean edge lengths h, both 95th percentiles: the mirror residual of a surface
/// is that of the distance from g_j(x_i) to the surface over the vertices (and over the maps),
/// so a part that does not match is not averaged away; the cut's is that of the distance from
/// the mapped cut (sampled) to the cut.

#include "cutflow/geometry/triangle_mesh.h"

#include <memory>
#include <string>
#include <vector>

namespace cutflow {

class ClosestPointTree;

/// \brief A reflection (plane n·x = offset, |n| = 1) or a K-fold rotation about an axis through
/// `point`.
struct SymmetryTransform {
  bool reflection = true;
  Eigen::Vector3d normal{1, 0, 0};
  double offset = 0;
  Eigen::Vector3d axis{0, 0, 1};
  Eigen::Vector3d point{0, 0, 0};
  int k = 2;
  double residual = 0;  ///< mirror residual of the surface (95th percentile), mean edge lengths
  /// The non-identity isometries g_1 … g_m (m = 1 for a reflection, K − 1 for a rotation).
  std::vector<Eigen::Matrix<double, 3, 4>> maps() const;
  /// "plane:NX,NY,NZ,D" or "rotation:AX,AY,AZ,K" (point: the centroid), full precision.
  std::string spec() const;
};

/// \brief Checks a spec: "" (none), "auto", "plane:NX,NY,NZ,D", "rotation:AX,AY,AZ,K" (K ≥ 2).
/// \throws ArgumentError naming symmetry (--symmetry).
void check_symmetry_spec(const std::string& spec);

/// \brief The transform of a spec on `tm` (a rotation's axis passes through the area
/// centroid); "auto" detects the best reflection plane (detect_reflection_plane). Fills residual.
/// \throws InvalidInputError for auto when the best residual exceeds `tolerance` (in mean edge
///         lengths), with that residual in the message.
SymmetryTransform symmetry_transform(const std::string& spec, const TriangleMesh& tm,
                                     double tolerance);

/// \brief Candidate planes through the area centroid normal to the principal axes, each refined
/// ICP-style (mirror the vertices, match them to their closest surface points, refit the plane
/// to the pairs) and scored by its mirror residual; the best one.
SymmetryTransform detect_reflection_plane(const TriangleMesh& tm);

/// \brief Mirror residual of `tm` under `t`, in mean edge lengths.
double surface_residual(const TriangleMesh& tm, const SymmetryTransform& t);

/// \brief The cut's residual under `t`: polylines sampled every h/4, each sample mapped by every
/// g_j, the 95th percentile of its distance to the nearest cut segment, over h.
double cut_residual(const std::vector<Eigen::MatrixX3d>& polylines, const SymmetryTransform& t,
                    double mean_edge);

/// \brief Symmetrizes level sets on one mesh (the flow's normalized copy: maps are computed in
/// input units and rescaled, see `scale`).
class LevelSetSymmetrizer {
 public:
  /// \param tm the mesh in the units of `t`
  LevelSetSymmetrizer(const TriangleMesh& tm, const SymmetryTransform& t);
  /// \brief The region permutation of every map, from φ (#V×N, region = argmin; N = 1: the sign,
  /// +1 if g_j keeps the sides, −1 if it swaps them). Called once on the initial φ.
  void choose_permutations(const Eigen::MatrixXd& phi);
  /// \brief φ ← mean of φ and its mapped, relabelled images.
  void apply(Eigen::MatrixXd& phi) const;
  void apply(Eigen::VectorXd& phi) const;
  /// The permutation of map j (region k ↦ perm[j][k]); two regions: {0} keep, {1} swap.
  const std::vector<std::vector<int>>& permutations() const { return perms_; }

 private:
  std::vector<SparseMatrix> images_;     // S_j: #V×#V interpolation at g_j(x_i)'s closest point
  std::vector<std::vector<int>> perms_;  // per map
  Eigen::VectorXd area_;                 // vertex areas (overlap weights)
};

}  // namespace cutflow
