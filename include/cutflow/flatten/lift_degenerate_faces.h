#pragma once
/// \file lift_degenerate_faces.h
/// \brief Gives every face of a laid-out chart a UV area that no reader's rounding turns ≤ 0.
///
/// The conformal map keeps a sliver's shape: a face whose 3D area is 1e-11 of its longest edge
/// squared gets about as little in UV, and a face of zero 3D area gets zero. The solve's error
/// (≈ 1e-12 of the chart's size) and the layout's rotation and translation (to coordinates of
/// ~1e5 on peterbilt_truck) then put such a face's corners on one line or the wrong way round,
/// and any tool reading the UVs counts a flip. face_is_flipped() forgives a face degenerate in 3D
/// and in UV alike; a reader of the file does not.
///
/// A face is safe when its signed UV area, computed in doubles, is at least kSafeAreaRatio of
/// its longest UV edge squared: above the rounding of any reader's formula on the same doubles,
/// so every reader finds it counter-clockwise. An unsafe face gets one corner moved straight off
/// its opposite edge, to the height that gives the face its 3D area times the chart's area scale,
/// or if that spoils a neighbour 10×, 100×, … less, down to kLiftAreaRatio·ℓ². A move is kept only
/// if every face around the corner that was safe stays safe, none that was not loses area, and, for
/// a boundary corner, its two boundary edges cross no other boundary edge. The corner facing the
/// longest edge is tried first, as it moves least: the tip of a sliver ear along the boundary,
/// which has no other face, or a near corner of a needle.

#include "cutflow/geometry/triangle_mesh.h"

#include <vector>

namespace cutflow {

/// Safe: signed UV area ≥ this × longest UV edge². Any formula for the area of three doubles
/// (differences, two products, one subtraction) errs by at most about 2.5 ε ℓ²; this is 16 ε.
constexpr double kSafeAreaRatio = 16 * 2.220446049250313e-16;
/// The least area a lifted face is given (× longest UV edge²): 4× the safe one, so that a
/// sliver in a fan of slivers can be lifted by a move its neighbours can afford.
constexpr double kLiftAreaRatio = 4 * kSafeAreaRatio;

/// \brief Whether the UV triangle (u0, u1, u2) is counter-clockwise for any reader of its
/// doubles (see the file comment).
bool uv_area_is_safe(const Eigen::Vector2d& u0, const Eigen::Vector2d& u1,
                     const Eigen::Vector2d& u2);

/// \brief What lift_degenerate_faces() did.
struct LiftResult {
  int unsafe_before = 0;  ///< faces whose UV area was not safe
  int lifted = 0;         ///< of them, made safe
  int left = 0;           ///< still unsafe (no move kept every neighbour safe)
};

/// \brief Moves corners of `uv` (#V×2, a map of `disk`) until every face's UV area is safe, or
/// no move keeps its neighbours safe (see the file comment).
/// \param disk the 3D mesh, faces consistently oriented (counter-clockwise in `uv`)
/// \param boundary the boundary loop of `disk` (vertex ids); its vertices may move too
LiftResult lift_degenerate_faces(const TriangleMesh& disk, const std::vector<int>& boundary,
                                 Eigen::MatrixX2d& uv);

}  // namespace cutflow
