#pragma once
/// \file cut_surface_mesh.h
/// \brief The cut mesh as a CGAL Surface_mesh (kept apart from extract_cut_mesh.h so that the
/// numerical stages do not compile CGAL's headers).

#include "cutflow/core/types.h"
#include "cutflow/cut/extract_cut_mesh.h"

namespace cutflow {

/// \brief The cut mesh as a CGAL Surface_mesh; vertex i and face f are vertex i and face f of
/// `cut.tm`. Property maps: "f:region" (int, the side: 0 or 1, or the region id), "f:parent" (int,
/// parent face), "v:is_cut" (bool, true for crossing vertices). \throws TopologyError if CGAL
/// refuses a face (non-manifold parent).
Mesh cut_surface_mesh(const CutMesh& cut);

}  // namespace cutflow
