#pragma once
/// \file density.h
/// \brief Space-filling curves (paper Sec. 7.4): the Yamabe source K replaced by a target density,
/// the gradual lowering of the length weight, and the spacing metrics of the resulting curve.
///
/// The flow solves Δu = −K on both sides of the cut (u = 0 on the cut); cuts concentrate where
/// |K| is large. Replacing K by a positive density ρ (any constant, Sec. 7.4) makes the cut
/// space itself by ρ instead, still adapted to the shape through Δ. The density is scaled to the
/// total ∫ρ dA = 4π (a sphere's total curvature), so a run's weights (length weight, time step)
/// behave as on a sphere of the same area, also on a torus or a flat sheet where ∫K ≈ 0.

#include "cutflow/geometry/triangle_mesh.h"

#include <string>
#include <vector>

namespace cutflow {

struct DensityOptions {
  enum class Kind {
    Curvature,  ///< the paper's flow: ρ = K (default)
    Uniform,    ///< ρ = 4π / area everywhere
    Painted,    ///< ρ ∝ vertex_weights (Thermal element design, Fig. 18)
  } kind = Kind::Curvature;
  /// Painted: one weight ≥ 0 per mesh vertex, not all 0 (scale irrelevant).
  Eigen::VectorXd vertex_weights;
};

/// \brief "curvature", "uniform" or "painted".
std::string to_string(DensityOptions::Kind kind);

/// \brief The Yamabe source per face (a pointwise value, integrated later over each sub-face):
/// the pointwise Gaussian curvature K_f = Θ_f / A_f for Kind::Curvature; otherwise ρ_f with
/// Σ_f ρ_f A_f = 4π, ρ_f = c for Uniform and c·(w_a + w_b + w_c)/3 for Painted.
/// \throws InvalidInputError if the painted weights have the wrong size, are negative, non-finite
///         or integrate to 0.
Eigen::VectorXd yamabe_face_source(const TriangleMesh& tm, const DensityOptions& density);

/// \brief The length weight of iteration k of a schedule lowering it from `from` to `to`
/// geometrically over `span` iterations (then `to`), rounded to the ladder from·2^(−j/8) (so a
/// run factors the length step for at most 8 log2(from/to) + 1 weights). span ≤ 0 or from = to:
/// `to` throughout.
double scheduled_length_weight(double from, double to, int span, int k);

/// \brief How evenly a curve fills a surface: the Euclidean distance d_v from every vertex v to
/// the nearest segment of `polylines` (each row a point; consecutive rows joined).
struct CurveSpacing {
  double mean_distance = 0;
  double std_distance = 0;
  double cv = 0;  ///< std / mean, the coefficient of variation (0: no curve or mean 0)
  double max_distance = 0;
  double curve_length = 0;
};
CurveSpacing curve_spacing(const TriangleMesh& tm, const std::vector<Eigen::MatrixX3d>& polylines);

/// \brief Length of `polylines` in the half-space n·x > offset per unit area of the faces whose
/// centroid lies in it (a segment counts by its midpoint's side: segments are short against the
/// halves this compares). For the painted density's check.
double curve_length_per_area(const TriangleMesh& tm, const std::vector<Eigen::MatrixX3d>& polylines,
                             const Eigen::Vector3d& plane_normal, double offset);

}  // namespace cutflow
