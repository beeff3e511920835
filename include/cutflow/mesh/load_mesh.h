#pragma once
/// \file load_mesh.h
/// \brief The single input boundary: read a file as a polygon soup, repair it, orient it, build
/// a valid manifold triangle mesh, and report everything that was done.
///
/// Formats: OBJ, OFF, PLY (ascii, binary little/big endian), STL (ascii, binary), each also
/// gzip-compressed (detected by magic bytes, not by the name).

#include "cutflow/core/types.h"

#include <array>
#include <map>
#include <string>
#include <vector>

namespace cutflow {

struct LoadOptions {
  bool repair = true;  ///< repair the soup; if false, any defect is refused
  /// Components with fewer faces than this are removed (a repair, counted).
  int min_component_faces = 0;
  /// Components whose area is below this fraction of the total area are removed (0 = keep all).
  double min_component_area_fraction = 0.0;
};

/// \brief What the loader found and did. `repairs` counts each repair by name
/// (e.g. "merged_duplicate_vertices", "removed_degenerate_faces", "split_nonmanifold_vertices").
struct MeshReport {
  std::string path;
  std::string format;              ///< "obj", "off", "ply", "stl" (+ ".gz" when compressed)
  long input_vertices = 0;         ///< as stored in the file
  long input_faces = 0;            ///< polygons as stored in the file
  long triangulated_polygons = 0;  ///< input polygons with more than 3 corners (not a repair)
  long vertices = 0;               ///< of the final mesh
  long faces = 0;
  long edges = 0;
  int components = 0;
  int boundary_loops = 0;
  int euler_characteristic = 0;
  std::vector<int> genus_per_component;  ///< (2 − χ_c − b_c)/2 per component
  std::vector<int> boundary_loops_per_component;
  std::map<std::string, long> repairs;  ///< repair name → count (only nonzero ones)
  std::array<double, 3> bbox_min{{0, 0, 0}};
  std::array<double, 3> bbox_max{{0, 0, 0}};
  double mean_edge_length = 0;
  std::vector<std::string> warnings;

  long total_repairs() const;
  /// \brief One JSON object (no trailing newline).
  std::string to_json() const;
  /// \brief Human-readable multi-line summary.
  std::string to_text() const;
};

struct LoadResult {
  Mesh mesh;  ///< valid, oriented, manifold, triangles only, no garbage
  MeshReport report;
};

/// \brief Loads and repairs a mesh file.
/// \throws IoError if the file cannot be opened or is empty.
/// \throws InvalidInputError (one line, naming the file and the defect) for malformed files,
///         NaN/inf coordinates, bad indices, truncated data, lying headers, non-orientable
///         surfaces, and meshes still invalid after repair.
LoadResult load_mesh(const std::string& path, const LoadOptions& options = {});

/// \brief The same repairs and checks on arrays (#V×3 positions, #F×3 indices); `name` stands
/// for the path in the report and in messages.
/// \throws InvalidInputError for non-finite positions, indices out of range, no faces, or any
///         defect load_mesh() refuses.
LoadResult load_mesh(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F,
                     const std::string& name = "mesh arrays", const LoadOptions& options = {});

/// \brief Computes the topological and geometric fields of a report for an already valid mesh.
void fill_mesh_report(const Mesh& mesh, MeshReport& report);

}  // namespace cutflow
