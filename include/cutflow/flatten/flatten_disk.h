#pragma once
/// \file flatten_disk.h
/// \brief Conformal flattening of a topological disk at true scale, with the scale factor u = 0
/// on the boundary so that boundary lengths are kept (boundary first, Sawhney & Crane 2017).
///
/// Method: (1) Yamabe on the disk, Δu = −K with u|∂ = 0 (Δ PSD, K the interior face curvature);
/// (2) the integrated outward normal derivative v_i = (L u)_i + (W_F K)_i at boundary vertices;
/// (3) target exterior angles κ̃_i = (π − Θ_i) + v_i, since for the metric e^{2u} g the geodesic
/// curvature becomes k̃ ds̃ = (k + ∂u/∂n) ds and ds̃ = ds where u = 0; Σ κ̃_i = 2π by
/// Gauss–Bonnet; (4) the boundary polygon from the kept lengths and these turning angles, closed
/// by the smallest length change Σ (ℓ̃ − ℓ)²/ℓ (BFF's closure); (5) the interior as the cotan-
/// harmonic extension of both coordinates, which with a fixed boundary is also the LSCM
/// minimiser (the signed area depends on the boundary only). If triangles flip and the polygon
/// is convex, a Tutte embedding (uniform weights) onto the same polygon replaces it.

#include "cutflow/geometry/triangle_mesh.h"

#include <string>
#include <vector>

namespace cutflow {

/// \brief Parameters of flatten_disk().
struct FlattenDiskOptions {
  bool tutte_fallback = true;  ///< replace a flipped harmonic map by Tutte when the polygon is convex
};

/// \brief How the interior was placed.
enum class FlattenMethod { Harmonic, Tutte };
std::string to_string(FlattenMethod m);

/// \brief A flattened disk.
struct FlattenDiskResult {
  Eigen::MatrixX2d uv;             ///< #V×2 positions in the plane (input length units)
  Eigen::VectorXd u;               ///< #V Yamabe scale factor (0 on the boundary)
  std::vector<int> boundary;       ///< the boundary loop, counter-clockwise in the plane
  Eigen::VectorXd target_angles;   ///< per boundary vertex (loop order): κ̃_i (radians)
  double closure_error = 0;        ///< |Σ ℓ_i T_i| before closing, input units
  double max_length_change = 0;    ///< max |ℓ̃ − ℓ|/ℓ of the closed polygon
  int flipped_triangles = 0;       ///< faces with signed UV area ≤ 0 in the returned map
  FlattenMethod method = FlattenMethod::Harmonic;
  std::vector<std::string> warnings;
};

/// \brief Flattens a topological disk.
/// \param disk a connected mesh with χ = 1 and one boundary loop (see cut_to_disk()).
/// \throws TopologyError if it is not a disk; SolverError if a solve fails or gives non-finite values.
FlattenDiskResult flatten_disk(const TriangleMesh& disk, const FlattenDiskOptions& options = {});

/// \brief #F signed areas of the faces of `tm` mapped to `uv` (positive = counter-clockwise).
Eigen::VectorXd signed_uv_areas(const TriangleMesh& tm, const Eigen::MatrixX2d& uv);

}  // namespace cutflow
