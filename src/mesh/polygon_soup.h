#pragma once
// Internal to the input boundary (src/mesh): the polygon soup every reader produces and the
// soup-level repairs that run before CGAL builds a halfedge mesh. Not part of the public API.

#include "cutflow/core/types.h"

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace cutflow::internal {

/// \brief A point's exact coordinates as a hash key, +0 and −0 the same (STL welding, merging
/// duplicate points).
inline std::array<double, 3> point_key(double x, double y, double z) {
  return {{x == 0 ? 0.0 : x, y == 0 ? 0.0 : y, z == 0 ? 0.0 : z}};
}
/// \brief Hash of point_key() (FNV-1a over the bit patterns).
struct PointHash {
  std::size_t operator()(const std::array<double, 3>& a) const {
    std::size_t h = 1469598103934665603ull;
    for (double d : a) {
      std::uint64_t u;
      std::memcpy(&u, &d, 8);
      h = (h ^ u) * 1099511628211ull;
      h ^= h >> 29;
    }
    return h;
  }
};

/// A polygon soup as read from a file: points and 0-based polygons, indices already checked
/// to be in range.
struct PolygonSoup {
  std::vector<Point3> points;
  std::vector<std::vector<std::size_t>> polygons;
  std::string format;                 ///< "obj", "off", "ply", "stl" (+ ".gz")
  std::vector<std::string> warnings;  ///< non-fatal oddities of the file (trailing data, ...)
  /// PLY only: the scalar vertex properties the reader was asked for, one value per point
  /// (read_polygon_soup's `vertex_properties`).
  std::map<std::string, std::vector<double>> vertex_properties;
};

/// \brief Reads the whole file into memory.
/// \throws IoError if the file cannot be opened or read, or is empty.
std::string read_file_bytes(const std::string& path);

/// \brief Inflates a gzip stream (all members). `name` is used in messages.
/// \throws InvalidInputError on truncated or corrupt data, or a size above the safety limit.
std::string gunzip_bytes(const std::string& data, const std::string& name);

/// \brief Parses bytes (already decompressed) into a soup. `ext` is the lowercase extension
/// without ".gz" ("obj", ...); an unknown extension falls back to sniffing the content.
/// `vertex_properties`: names of scalar PLY vertex properties to keep in the soup (a PLY that
/// lacks one, or any other format, is an error naming the property).
/// \throws InvalidInputError naming `name` and the defect.
PolygonSoup parse_polygon_soup(const std::string& bytes, const std::string& ext,
                               const std::string& name,
                               const std::vector<std::string>& vertex_properties = {});

/// \brief read_file_bytes + gzip detection (magic 1f 8b) + parse_polygon_soup.
PolygonSoup read_polygon_soup(const std::string& path,
                              const std::vector<std::string>& vertex_properties = {});

// === Soup repairs (repair_soup.cpp). Each returns how many elements it changed. ===

/// Splits polygons with more than 3 corners into triangles (ear clipping, fan fallback).
long triangulate_polygons(PolygonSoup& soup);
/// Merges points with bit-identical coordinates; returns the number of points removed.
long merge_duplicate_points(PolygonSoup& soup);
/// Removes polygons with fewer than 3 corners or a repeated index.
long remove_degenerate_faces(PolygonSoup& soup);
/// Removes triangles of area <= rel_threshold * bbox_diagonal².
long remove_zero_area_faces(PolygonSoup& soup, double rel_threshold);
/// Removes triangles whose vertex set repeats an earlier one (whatever the orientation).
long remove_duplicate_faces(PolygonSoup& soup);
/// Removes points no polygon references and renumbers the polygons.
long remove_unreferenced_points(PolygonSoup& soup);

/// What the orientation analysis of a triangle soup found.
struct OrientationAnalysis {
  bool is_orientable = true;
  long faces_to_flip = 0;         ///< minimal flips, per edge-connected piece
  long nonmanifold_edges = 0;     ///< edges with more than two incident triangles
  std::size_t conflict_face = 0;  ///< a face on an orientation conflict (if not orientable)
};

/// \brief Propagates orientation across manifold edges; a parity conflict means the surface
/// is non-orientable (a Möbius strip), which no repair can fix.
OrientationAnalysis analyse_orientation(const PolygonSoup& soup);

}  // namespace cutflow::internal
