#pragma once
/// \file write_pattern.h
/// \brief Writers for flat patterns: an OBJ with texture coordinates and an SVG sewing pattern
/// (true-scale panel outlines, optional seam allowance, matching seam labels).

#include "cutflow/flatten/flatten_cut.h"

#include <string>

namespace cutflow {

/// \brief A paper size in millimetres (portrait: width ≤ height is not required).
struct SheetSize {
  std::string name = "A4";  ///< "A4", "letter", or "210x297mm" as given
  double width = 210, height = 297;
};

/// \brief Parses `A4|A3|A2|A1|A0|letter|WxHmm` (case-insensitive names; W, H > 0 and finite).
/// \throws ArgumentError naming the choices on anything else.
SheetSize parse_sheet_size(const std::string& text);

/// \brief Millimetres per unit of `mm|cm|m|in`. \throws ArgumentError naming the choices.
double parse_length_unit(const std::string& text);

/// \brief Parameters of the pattern writers.
struct PatternSvgOptions {
  /// millimetres on paper per mesh unit; 0 (or less): fit the whole pattern onto one sheet at
  /// the largest round scale (1, 1.2, 1.5, 2, 2.5, 3, 3.5, 4, 4.5, 5, 6, 7, 8, 9 × 10^k mm per
  /// unit)
  double mm_per_unit = 1000.0;
  std::string unit;                 ///< declared input unit ("mm", "cm", "m", "in") or "" (unknown)
  double unit_mm = 0;               ///< millimetres per input unit when `unit` is declared, else 0
  SheetSize sheet;                  ///< the printed page
  double seam_allowance = 0.0;      ///< offset of the cutting line, in mm on paper (0: none drawn)
  double seam_allowance_units = 0;  ///< the same in input units; used instead when > 0
  double margin = 10.0;             ///< sheet margin, mm (the footer with the scale bar sits in it)
  double gutter = 4.0;              ///< gap between panels on a page, mm (plus the allowance)
  bool seam_labels = true;      ///< label both sides of every seam ("A1", "A2", …) with notches
  double label_size = 4.0;      ///< largest seam-label font size, mm
  double min_label_size = 1.2;  ///< smallest seam-label font size, mm (below it a label is skipped)
  double repeat_spacing = 120.0;  ///< seams longer than this (mm on paper) repeat label and notch
};

/// \brief A seam between two chart boundary runs: the same cut-mesh edges on both panels.
struct SeamLabel {
  std::string label;
  int chart[2] = {-1, -1};      ///< the two charts (may be equal for an extra cut)
  Eigen::Vector2d position[2];  ///< label anchor on each chart: midpoint of the same seam edge
                                ///< (laid-out UV units)
  Eigen::Vector2d inward[2];    ///< unit normal into each chart at the anchor
  double length = 0;            ///< 3D length of the seam
  /// Per side, the boundary edges of the run (edge j joins boundary[j] and boundary[j+1]);
  /// edges[1][i] is the same cut-mesh edge as edges[0][i], so side 1 is walked against its own
  /// boundary order.
  std::vector<int> edges[2];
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

/// \brief What write_pattern_files() laid out and wrote.
struct PatternSummary {
  double mm_per_unit = 0;  ///< the scale used (mm on paper per input unit)
  std::string scale_text;  ///< as stated on the scale bar, e.g. "1:1" or "1 unit = 50 mm"
  int pages = 0;           ///< sheets (pattern-1.svg … when more than one)
  int panels = 0;
  int seams = 0;
  int labels_placed = 0;   ///< seam-label instances drawn (both sides, all repeats)
  int labels_skipped = 0;  ///< instances that fit neither inside their panel nor just outside it
  int notches = 0;         ///< notch marks drawn (both sides)
  std::vector<std::string> files;     ///< written file names (no directory)
  std::vector<std::string> warnings;  ///< degraded output, one line each (e.g. skipped labels)
};

/// \brief The SVG text of the whole pattern (all sheets side by side when there are several):
/// a `<style>` block, per chart a `<g id="panel_N">` with a stroked closed `<path>` outline
/// (class "outline"), optional seam allowance (class "allowance"), notches (class "notch"), seam
/// labels (`<text class="seam-label">`) and a panel id (`<text class="panel-id">`), and a
/// `<g id="scale-bar">`. Coordinates are millimetres on paper with y pointing down. Every text
/// has `textLength` and `font-size`: its box is textLength wide and font-size tall, from 0.86 em
/// above the baseline, centred on `x` (text-anchor middle), turned by its `rotate(a x y)`;
/// no two boxes overlap.
std::string pattern_svg(const FlattenResult& result, const PatternSvgOptions& options = {});

/// \brief Writes pattern_svg() to `path` (atomically).
void write_pattern_svg(const std::string& path, const FlattenResult& result,
                       const PatternSvgOptions& options = {});

/// \brief Writes `pattern.svg` (the whole layout), `pattern-1.svg` … (one per sheet, only when
/// there are several), `pattern.dxf` (the whole layout in mm, DXF R12: outlines and allowances as
/// closed POLYLINEs, notches as LINEs, ids and labels as TEXT) and `seams.json` (every seam:
/// label, the two panels, their boundary ranges and lengths) into `outdir`.
PatternSummary write_pattern_files(const std::string& outdir, const FlattenResult& result,
                                   const PatternSvgOptions& options = {});

/// \brief Writes `pattern.obj`, `pattern.svg` and `flatten_report.json` into `outdir`.
/// \param positions the cut mesh positions to write in the OBJ (same topology as the cut)
void write_flatten_outputs(const std::string& outdir, const FlattenResult& result,
                           const TriangleMesh& positions, const PatternSvgOptions& options = {});

}  // namespace cutflow
