#pragma once
/// \file mesh_generators.h
/// \brief Synthetic test meshes built in code (pmp style).

#include "cutflow/geometry/triangle_mesh.h"

namespace cutflow::test {

/// Unit icosphere: the icosahedron subdivided `levels` times, vertices projected to the sphere.
/// levels=0: 12 vertices; each level multiplies faces by 4 (level 5: 10242 vertices).
TriangleMesh icosphere(int levels);
/// Flat unit disk in the z=0 plane: `rings` concentric rings, about equilateral triangles,
/// boundary vertices exactly on the unit circle.
TriangleMesh flat_disk(int rings);
/// Regular tetrahedron, octahedron.
TriangleMesh tetrahedron();
TriangleMesh octahedron();
/// Torus with radii R, r, n×m quads split into triangles.
TriangleMesh torus(double R, double r, int n, int m);
/// Open cylinder of radius 1, height h, n around, m along.
TriangleMesh open_cylinder(double h, int n, int m);
/// Three-region level set: φ_k = −d_k·(x − c) for three directions d_k 120° apart around the z
/// axis, c = (0.05, 0.03, 0), so region k is where d_k·(x − c) is largest; on a sphere the
/// sectors meet near both poles, and the offset keeps the junction off the pole vertices (no
/// exact ties). #V×3.
Eigen::MatrixXd three_sectors(const TriangleMesh& tm);
/// A deterministic, non-trivial n×cols right-hand side: sin(0.37 i + 1.3 j) + 0.1 j.
Eigen::MatrixXd wavy_columns(int n, int cols);
/// Writes an OFF file (for loader and CLI tests).
void write_off(const TriangleMesh& tm, const std::string& path);

}  // namespace cutflow::test
