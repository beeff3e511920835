#pragma once
/// \file split_chart.h
/// \brief Injective true-scale flattening of a disk by splitting it where the conformal map fails.
///
/// flatten_disk()'s conformal map (u = 0 on the boundary) keeps every boundary length, but its
/// boundary polygon can cross itself (a strip that winds more than once around, an arm that
/// curls back onto the body) or the interior can flip. Then the disk is cut in two along a short
/// interior edge path through the trouble and each part is flattened again, recursively:
///  - boundary crossing between boundary edges i and j: the path joins the two boundary points
///    where the 3D (edge-graph) distances to edge i and to edge j are equal, one on each boundary
///    arc between i and j, so it separates the two overlapping parts about half-way between them
///    (for a strip: straight across it);
///  - flips only: the path runs from a vertex of a flipped triangle to the boundary in two
///    directions (the second leg avoiding the first and ending at least as far along the
///    boundary as the path is long, so neither part is a sliver);
///  - when neither exists: a path separating two boundary vertices the map put at one point (a
///    closed slit), or a crossing's path with every vertex of both arcs a candidate.
/// Each part is a disk whose whole boundary, the new cut included, keeps u = 0 and its 3D
/// lengths, so both sides of a split sew back edge for edge. Only a part that still fails at the
/// depth limit, or for which no path is found, gets flatten_disk()'s Tutte fallback.

#include "cutflow/flatten/flatten_disk.h"

#include <array>
#include <string>
#include <vector>

namespace cutflow {

/// \brief Parameters of flatten_disk_split().
struct SplitFlattenOptions {
  FlattenDiskOptions flatten;  ///< per part; its tutte_fallback applies to the leaves only
  /// Splits along one branch of the recursion, not counting those that cut off under 2% of the
  /// part's faces (a corner or a thin tongue: the part's own failure is still to be split).
  /// 16, not 8: on artdemo_nonmanifold's input (`--remesh auto`) 8 ran out on a genus-2 patch
  /// whose splits mostly cut off small pieces, and 7 charts fell back to Tutte circles (4 with
  /// 16). max_pieces bounds the work either way.
  int max_depth = 16;
  int max_pieces = 64;         ///< total parts of one disk
};

/// \brief One part of the split disk and its flattening.
struct FlatPiece {
  TriangleMesh disk;                 ///< the part (its own vertex numbering)
  std::vector<int> vertex_to_input;  ///< #V_part: part vertex → input disk vertex
  std::vector<int> face_to_input;    ///< #F_part: part face → input disk face
  FlattenDiskResult flat;            ///< flatten_disk() of the part
  int depth = 0;                     ///< splits above it (0: the input was not split)
};

/// \brief The parts of a disk and the paths it was split along.
struct SplitFlattenResult {
  std::vector<FlatPiece> pieces;
  std::vector<std::array<int, 2>> split_edges;  ///< edges of the split paths (input disk vertices)
  double split_length = 0;                      ///< their total 3D length
  std::vector<std::string> notes;               ///< one line per split and per fallback
};

/// \brief Flattens a disk injectively at true scale, splitting it where needed (file comment).
/// \throws TopologyError if `disk` is not a disk; SolverError as flatten_disk().
SplitFlattenResult flatten_disk_split(const TriangleMesh& disk,
                                      const SplitFlattenOptions& options = {});

/// \brief `disk` cut in two along `path` (an edge path between two boundary vertices through the
/// interior, e.g. split_path() of a map that is not injective) and each part flattened by
/// flatten_disk_split() below depth 1; no pieces if the path does not leave two disks.
SplitFlattenResult flatten_disk_split_along(const TriangleMesh& disk, const std::vector<int>& path,
                                            const SplitFlattenOptions& options = {});

/// \brief The split path for a failed conformal map `failed` of `disk` (see the file comment):
/// a simple edge path between two distinct boundary vertices through the interior (its inner
/// vertices are interior vertices, no edge is a boundary edge). Empty if none is found.
std::vector<int> split_path(const TriangleMesh& disk, const FlattenDiskResult& failed);

}  // namespace cutflow
