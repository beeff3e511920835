#pragma once
/// \file write_preview.h
/// \brief preview.png, a thumbnail drawn without a browser: on the left the mesh shaded in a
/// fixed three-quarter view (orthographic, z-buffered), each chart in its own colour and the
/// cut lines (chart boundaries) dark; on the right the flat pattern, panels in the same colours.

#include "cutflow/flatten/flatten_cut.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cutflow {

/// \brief An RGB image, row-major from the top, 3 bytes a pixel.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
};

/// \brief The colour of chart \p i in preview.png, pattern fills and report.html (RGB in [0, 1]):
/// well-separated hues in golden-ratio steps.
std::array<double, 3> chart_color_rgb(int i);

/// \brief Renders the preview (white background). \p width ≥ 2, \p height ≥ 1.
RgbImage render_preview(const FlattenResult& result, int width = 1024, int height = 512);

/// \brief Writes an RGB image as PNG (8-bit, no interlace, zlib-compressed) atomically.
/// \throws IoError if the file cannot be written.
void write_png(const std::string& path, const RgbImage& image);

/// \brief render_preview() written to \p path as PNG.
void write_preview_png(const std::string& path, const FlattenResult& result, int width = 1024,
                       int height = 512);

}  // namespace cutflow
