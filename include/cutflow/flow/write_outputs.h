#pragma once
/// \file write_outputs.h
/// \brief Files written by `cutflow flow`: the cut as polylines, the split mesh grouped by
/// region, per-vertex fields. Every file is written to a temporary name and renamed when
/// complete, so a crash never leaves a half-written output.

#include "cutflow/core/atomic_file.h"
#include "cutflow/cut/extract_cut_mesh.h"

#include <string>
#include <utility>
#include <vector>

namespace cutflow {

/// \brief OBJ with `v` lines for the cut vertices and one `l` line per polyline.
/// \param positions the cut mesh in output units (usually MultiRegionFlow::cut_mesh_input_units()).
void write_cut_polylines_obj(const std::string& path, const CutMesh& cut,
                             const TriangleMesh& positions);

/// \brief OBJ of the split mesh, one group `region_<s>` per side.
void write_cut_mesh_obj(const std::string& path, const CutMesh& cut, const TriangleMesh& positions);

/// \brief ASCII PLY of the parent mesh with named per-vertex scalar properties.
/// \param fields (name, #V values) pairs, e.g. {"phi", φ}, {"u", u}
void write_fields_ply(const std::string& path, const TriangleMesh& parent,
                      const std::vector<std::pair<std::string, Eigen::VectorXd>>& fields);

/// \brief OBJ with `v` lines for the cut vertices and one `l` line per polyline of a cut network
/// with triple points: the segments chained by chain_cut_segments() into maximal chains between
/// triple points / boundary ends, and closed loops (first vertex repeated).
/// \param segments pairs of cut-mesh vertex indices (≥ num_parent_vertices)
void write_cut_segments_obj(const std::string& path, int num_parent_vertices,
                            const std::vector<std::array<int, 2>>& segments,
                            const TriangleMesh& positions);

}  // namespace cutflow
