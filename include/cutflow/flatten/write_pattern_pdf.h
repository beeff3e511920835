#pragma once
/// \file write_pattern_pdf.h
/// \brief pattern.pdf: the pattern's sheets (pattern.svg, or pattern-1.svg … when there are
/// several) as one PDF, a page per sheet at the sheet's size (1:1 when printed without
/// scaling), rendered by librsvg onto a cairo PDF surface. Only in builds with librsvg and
/// cairo (Debian librsvg2-dev, installed by scripts/setup.sh).

#include <string>
#include <vector>

namespace cutflow {

/// \brief True when this build can write pattern.pdf.
bool pattern_pdf_available();

/// \brief Writes \p pdf_path from the SVG files \p pages, in order, atomically.
/// \throws IoError if a page cannot be read or the PDF cannot be written (or no PDF support).
void write_pattern_pdf(const std::string& pdf_path, const std::vector<std::string>& pages);

}  // namespace cutflow
