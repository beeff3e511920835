#pragma once
/// \file smooth_along_cut.h
/// \brief Smoothing of the velocity σ along the cut: sliver smoothing (paper Sec. 6.2) and
/// Sobolev smoothing (CutFlowOptions::velocity_smoothing).

#include "cutflow/cut/extract_multi_cut_mesh.h"
#include "cutflow/solve/yamabe.h"

#include <array>
#include <vector>

namespace cutflow {

/// \brief Per cut vertex (index v − num_parent_vertices, `count` of them): whether it is a corner
/// of a sub-triangle whose aspect ratio exceeds `max_aspect`.
std::vector<char> sliver_cut_vertices(const TriangleMesh& tm, int num_parent_vertices, int count,
                                      double max_aspect);

/// \brief 1D Laplacian smoothing along the cut (Sec. 6.2), per region: at cut vertices of
/// sub-triangles whose aspect ratio exceeds `max_aspect`, σ_{·,k} (#cut vertices × N) becomes the
/// mean over its cut neighbours that also meet region k.
Eigen::MatrixXd smooth_sliver_values(const MultiCutMesh& cut, const Eigen::MatrixXd& sigma,
                                     double max_aspect);

}  // namespace cutflow

namespace cutflow {

/// \brief Sobolev (H¹) smoothing of per-cut-vertex values along the cut curves: x solves
///   (M + s² K) x = M b
/// per column, with M the cut vertices' dual lengths and K the cut polylines' stiffness
/// (1/|segment| per segment). `tm` holds the cut vertices at rows num_parent_vertices + c;
/// `segments` are pairs of such rows; `active(c, k)` says whether cut vertex c takes part in
/// column k (a segment joins column k only if both its ends are active; inactive entries are
/// returned unchanged). The result is an H¹-preconditioned gradient: ⟨b, x⟩_M ≥ 0, so a descent
/// direction stays one, while oscillations shorter than `s` are damped (they lengthen the cut
/// at first order far more than they lower the distortion; see CutFlowOptions::velocity_smoothing).
/// s ≤ 0 returns `values`.
Eigen::MatrixXd sobolev_smooth_along_cut(
    const TriangleMesh& tm, int num_parent_vertices,
    const std::vector<std::array<int, 2>>& segments, const Eigen::MatrixXd& values,
    const Eigen::Matrix<char, Eigen::Dynamic, Eigen::Dynamic>& active, double s);

}  // namespace cutflow

namespace cutflow {

/// \brief Per cut vertex c (#cut vertices × N) and region k meeting it: λ_{c,k}, the first
/// variation of the cut's length per unit dual length when c moves into region k at unit speed
/// along the in-surface normal (the mean over c's segments of their normals towards k, in each
/// segment's parent face). The velocity σ_{c,k} moves the cut the same way (region k shrinks
/// where σ_{c,k} > 0), so for normal speeds w the cut length changes by Σ_c ½ Σ_k ℓ_{c,k} λ_{c,k}
/// w_{c,k} at first order (ℓ: cut_vertex_region_dual_lengths); the flow's model of E_distortion
/// changes by −Σ_c ½ Σ_k ℓ_{c,k} σ_{c,k} w_{c,k}. Measured by central differences along the
/// flow's own velocity on hand's default run (560 steps, issue 15): the length's first variation
/// came out at a median 1.12 of this prediction, E_distortion's at 0.18 of the model's (its
/// outliers at small dual lengths are far off). 0 where c has no segment on region k.
Eigen::MatrixXd cut_length_gradient_density(const MultiCutMesh& cut, const TriangleMesh& parent);

/// \brief ⟨a, b⟩ = Σ_c ½ Σ_k ℓ_{c,k} a_{c,k} b_{c,k}, the inner product of per-cut-vertex,
/// per-region speeds in which the first variations above are written.
double cut_inner_product(const Eigen::MatrixXd& ell, const Eigen::MatrixXd& a,
                         const Eigen::MatrixXd& b);

}  // namespace cutflow
