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
/// Writes an OFF file (for loader and CLI tests).
void write_off(const TriangleMesh& tm, const std::string& path);

}  // namespace cutflow::test
