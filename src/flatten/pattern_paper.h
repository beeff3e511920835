#pragma once
// Internal to the pattern writers: the charts on paper (millimetres, y pointing down), their
// placement on sheets, and the labels placed inside them. Used by write_pattern.cpp,
// pattern_pages.cpp and place_labels.cpp only.

#include "cutflow/flatten/write_pattern.h"

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace cutflow::pattern {

/// A text box on paper: centre, unit reading direction, half width and half height.
struct TextBox {
  Eigen::Vector2d center{0, 0};
  Eigen::Vector2d axis{1, 0};
  double half_width = 0, half_height = 0;
  std::array<Eigen::Vector2d, 4> corners() const;
};

/// Whether two boxes, each grown by `pad`, overlap (separating axes).
bool boxes_overlap(const TextBox& a, const TextBox& b, double pad);

/// Glyph advance of the monospace font the SVG asks for, in em.
constexpr double kGlyphAdvance = 0.6;
/// Where the baseline sits below a box's centre, in em (the box is 1 em tall, 0.86 em above it).
constexpr double kBaselineBelowCenter = 0.36;

/// A placed text.
struct PlacedText {
  std::string text, css_class;
  TextBox box;
  double size = 0;  ///< font size, mm
};

/// One chart on paper, in its own frame: paper = A·uv + b, the box [0, size] holds the outline,
/// allowance and notches.
struct PaperPanel {
  int chart = -1;
  std::string
      fallback;  ///< method of a chart that needed a fallback (or flips/overlaps), else empty
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  Eigen::Vector2d b{0, 0};
  Eigen::Vector2d size{0, 0};
  std::vector<Eigen::Vector2d> outline;    ///< boundary loop, panel frame
  std::vector<Eigen::Vector2d> allowance;  ///< seam-allowance loop (empty without one)
  std::vector<std::array<Eigen::Vector2d, 2>> notches;
  std::vector<PlacedText> texts;  ///< panel id first, then seam labels
  // Placement on the board (the whole layout): page and offset of the frame's origin.
  int page = -1;
  Eigen::Vector2d offset{0, 0};
  int tiles_x = 1, tiles_y = 1;  ///< > 1: larger than a sheet, printed on several
};

/// A sheet: its rectangle on the board (the whole layout), mm.
struct Page {
  Eigen::Vector2d origin{0, 0};
  int panel_tile = -1;  ///< ≥ 0: one tile of this oversized panel
  int tile_x = 0, tile_y = 0;
};

/// The paper layout of a pattern.
struct Paper {
  double mm_per_unit = 0;
  bool fitted = false;              ///< scale chosen to fit one sheet
  double sheet_w = 0, sheet_h = 0;  ///< of one page, mm
  double margin = 0,
         footer = 0;  ///< printable area: [margin, w−margin] × [margin, h−margin−footer]
  std::vector<PaperPanel> panels;
  std::vector<Page> pages;
  Eigen::Vector2d board{0, 0};  ///< size of the whole layout, mm
};

/// Paper frame of every chart at scale `s` (outline, allowance, box), not yet placed.
std::vector<PaperPanel> panels_at_scale(const FlattenResult& result, double s,
                                        const PatternSvgOptions& options);

/// Chooses the scale, packs the panels onto sheets and arranges the sheets on the board.
Paper lay_out_paper(const FlattenResult& result, const PatternSvgOptions& options);

/// Places the panel ids, notches and seam labels of every panel.
/// \returns the number of seam-label instances that found no room.
int place_labels(const FlattenResult& result, const std::vector<SeamLabel>& seams,
                 const PatternSvgOptions& options, Paper& paper);

/// Point of the open polyline `q` (cumulative lengths `cum`) at arc length `a`, and the index
/// of its segment.
Eigen::Vector2d point_at(const std::vector<Eigen::Vector2d>& q, const std::vector<double>& cum,
                         double a, int* segment = nullptr);

/// Where the side `side` of a seam runs on its panel (panel frame): polyline and cumulative
/// 2D lengths, plus the 3D cumulative lengths at the same vertices.
struct SeamPath {
  std::vector<Eigen::Vector2d> points;
  std::vector<double> cum2d, cum3d;
};
SeamPath seam_path(const FlattenResult& result, const SeamLabel& seam, int side,
                   const PaperPanel& panel);

/// Arc fractions (of the 3D length) of a seam's labels and notches.
std::vector<double> seam_marks(const SeamLabel& seam, double paper_length,
                               const PatternSvgOptions& o);

}  // namespace cutflow::pattern
