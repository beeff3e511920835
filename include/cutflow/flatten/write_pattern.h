#pragma once
/// \file write_pattern.h
/// \brief Writers for flat patterns: an OBJ with texture coordinates and an SVG sewing pattern
/// (true-scale panel outlines, optional seam allowance, matching seam labels).

#include "cutflow/flatten/flatten_cut.h"

#include <string>

namespace cutflow {

/// \brief Parameters of write_pattern_svg().
struct PatternSvgOptions {
  double mm_per_unit = 1000.0;     ///< millimetres per mesh unit (1000: the mesh is in metres)
  double seam_allowance = 0.0;     ///< offset of the cutting line, in mm (0: none drawn)
  double margin = 10.0;            ///< sheet margin, mm
  bool seam_labels = true;         ///< label both sides of every seam ("A1", "A2", …)
  double label_size = 4.0;         ///< font size, mm
};

/// \brief A seam between two chart boundary runs: the same cut-mesh edges on both panels.
struct SeamLabel {
  std::string label;
  int chart[2] = {-1, -1};         ///< the two charts (may be equal for an extra cut)
  Eigen::Vector2d position[2];     ///< label anchor on each chart: midpoint of the same seam edge (laid-out UV units)
  Eigen::Vector2d inward[2];       ///< unit normal into each chart at the anchor
  double length = 0;               ///< 3D length of the seam
};

/// \brief The seams of a flat pattern, each with a label position on both of its panels.
std::vector<SeamLabel> pattern_seams(const FlattenResult& result);

/// \brief Offsets a closed counter-clockwise polygon outward by `d` (miter joins, miters longer
/// than 4d are clipped to a bevel).
Eigen::MatrixX2d offset_polygon(const Eigen::MatrixX2d& polygon, double d);

/// \brief OBJ: `v` per cut-mesh vertex (positions of `positions`), `vt` per face corner, one
/// group `chart_<i>` per chart, faces as v/vt.
/// \throws IoError if the file cannot be written.
void write_pattern_obj(const std::string& path, const FlattenResult& result,
                       const TriangleMesh& positions);

/// \brief The SVG text of the pattern: one closed `<path>` outline per chart (class "outline"),
/// optional seam-allowance paths (class "allowance") and seam labels (class "seam-label").
std::string pattern_svg(const FlattenResult& result, const PatternSvgOptions& options = {});

/// \brief Writes pattern_svg() to `path` (atomically).
void write_pattern_svg(const std::string& path, const FlattenResult& result,
                       const PatternSvgOptions& options = {});

/// \brief Writes `pattern.obj`, `pattern.svg` and `flatten_report.json` into `outdir`.
/// \param positions the cut mesh positions to write in the OBJ (same topology as the cut)
void write_flatten_outputs(const std::string& outdir, const FlattenResult& result,
                           const TriangleMesh& positions, const PatternSvgOptions& options = {});

}  // namespace cutflow
