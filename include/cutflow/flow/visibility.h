#pragma once
/// \file visibility.h
/// \brief Hiding seams from cameras (paper Sec. 7.1, Fig. 11): the penalty η_i = v_i n_i·E_i,
/// v the visibility of vertex i from the camera (ray cast against the mesh on CGAL's AABB tree,
/// then smoothed), n_i its vertex normal and E_i the unit vector towards the camera. Several
/// cameras: the largest η over them. The penalty is added to a painted one (vertex_penalty.h).

#include "cutflow/geometry/triangle_mesh.h"

#include <string>
#include <vector>

namespace cutflow {

/// \brief Camera positions from specs "X,Y,Z" (a point, input units) or "views:K" (K cameras
/// spread evenly on a sphere of 3× the bounding radius around the centroid, Fibonacci lattice).
/// \throws ArgumentError for a malformed spec (field hide_from, flag --hide-from).
std::vector<Eigen::Vector3d> camera_positions(const std::vector<std::string>& specs,
                                              const TriangleMesh& tm);
/// \brief Checks the syntax of the specs without a mesh. \throws ArgumentError.
void check_camera_specs(const std::vector<std::string>& specs);

/// \brief Area-weighted unit vertex normals.
Eigen::MatrixX3d vertex_normals(const TriangleMesh& tm);

/// \brief Per vertex: 1 if the segment from the vertex (moved 1e-3 mean edge lengths towards
/// the camera) to the camera meets no face, else 0; 0 too when the camera is behind the surface
/// there (n·E ≤ 0).
Eigen::VectorXd vertex_visibility(const TriangleMesh& tm, const Eigen::Vector3d& camera);

struct VisibilityPenalty {
  Eigen::VectorXd eta;                ///< #V, in [0, weight]
  std::vector<int> visible_vertices;  ///< per camera: vertices it sees
  std::vector<std::string> warnings;  ///< e.g. a camera inside the mesh
};

/// \brief η_i = weight · max over cameras of v_i max(0, n_i·E_i), v the visibility smoothed by
/// one implicit diffusion step over the length `smoothing`·√A (A the surface's area),
/// (W_V + t L) v_s = W_V v with t = (smoothing·√A)². The default 0.04√A is two mean edge lengths
/// on spot (5856 faces); a length of the surface, so the same on any triangulation of it.
/// \throws InvalidInputError if no camera sees any vertex.
VisibilityPenalty visibility_penalty(const TriangleMesh& tm,
                                     const std::vector<Eigen::Vector3d>& cameras, double weight,
                                     double smoothing = 0.04);

/// \brief Length of the polylines (input units) visible from `camera`: each segment is sampled
/// at `samples` points, a sample is visible when the segment from it (moved 1e-2 mean edge
/// lengths towards the camera) to the camera meets no face of `tm`.
double visible_length(const TriangleMesh& tm, const std::vector<Eigen::MatrixX3d>& polylines,
                      const Eigen::Vector3d& camera, int samples = 4);

}  // namespace cutflow
