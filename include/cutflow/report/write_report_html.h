#pragma once
/// \file write_report_html.h
/// \brief report.html: one self-contained page that opens from file:// with no network. The
/// summary (status, warnings, metrics), the plots over iterations (E_total, E_distortion, cut
/// length), the options, the time per stage and the flat pattern (pattern.svg inlined) are
/// static HTML/SVG written here, so they show even where no script runs. The 3D view (three.js,
/// pinned in cmake/three_js.lock, inlined as classic scripts) draws the mesh coloured by chart
/// or by per-face area distortion, with the cut lines and orbit controls; hovering a panel of
/// the pattern highlights its chart in 3D.
///
/// `<body>` carries `data-status`: "loading" until the view has drawn, then "ready", or
/// "error: <why>" when it cannot draw (no WebGL, viewer not built in, a script error);
/// `data-console-errors`: the number of console errors and uncaught errors seen by the page;
/// `data-faces` / `data-faces-shown` / `data-decimated`: the 3D view's mesh size (a mesh above
/// ReportHtmlOptions::max_display_faces is decimated for display, and the page says so).

#include "cutflow/flatten/flatten_cut.h"

#include <string>
#include <vector>

namespace cutflow {

struct ReportHtmlOptions {
  /// Above this many faces the 3D view shows a decimated mesh (vertex clustering per chart), so
  /// the page stays small (about 20 bytes a face shown, plus ~0.7 MB of scripts).
  long max_display_faces = 120000;
};

/// \brief What the page shows.
struct ReportHtmlInput {
  std::string title;        ///< e.g. the input mesh's file name
  std::string report_json;  ///< the text of report.json (summary, options, iterations...)
  const FlattenResult* flat = nullptr;  ///< the charts; nullptr: no 3D view (e.g. --no-flatten)
  std::string pattern_svg;              ///< the text of pattern.svg, inlined; "" for none
};

/// \brief What report_html() produced.
struct ReportHtmlSummary {
  std::size_t bytes = 0;
  long faces = 0;        ///< faces of the charts
  long faces_shown = 0;  ///< in the 3D view (< faces when decimated)
  bool decimated = false;
  bool viewer_built_in = false;       ///< three.js was compiled in (report_viewer_built_in())
  std::vector<std::string> warnings;  ///< degraded page (no viewer, decimated view)
};

/// \brief True when this build carries three.js (cmake/vendor_three_js.cmake found it).
bool report_viewer_built_in();

/// \brief What the page for \p flat will say it lacks (report_html() lists the same lines in
/// ReportHtmlSummary::warnings): no viewer built in, a view decimated for display.
std::vector<std::string> report_html_warnings(const FlattenResult* flat,
                                              const ReportHtmlOptions& options = {});

/// \brief The page. \throws InvalidInputError if report_json is not valid JSON.
std::string report_html(const ReportHtmlInput& input, const ReportHtmlOptions& options = {},
                        ReportHtmlSummary* summary = nullptr);

/// \brief report_html() written atomically to \p path. \throws IoError if it cannot be written.
ReportHtmlSummary write_report_html(const std::string& path, const ReportHtmlInput& input,
                                    const ReportHtmlOptions& options = {});

}  // namespace cutflow
