#pragma once
/// \file types.h
/// \brief Basic types shared by every stage: the CGAL kernel and mesh, Eigen aliases.

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include "cutflow/core/eigen_types.h"

namespace cutflow {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point3 = Kernel::Point_3;
using Vector3 = Kernel::Vector_3;
/// The mesh every stage reads: a halfedge surface mesh with double coordinates.
using Mesh = CGAL::Surface_mesh<Point3>;
using VertexIndex = Mesh::Vertex_index;
using FaceIndex = Mesh::Face_index;
using EdgeIndex = Mesh::Edge_index;
using HalfedgeIndex = Mesh::Halfedge_index;

}  // namespace cutflow
