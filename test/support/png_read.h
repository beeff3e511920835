#pragma once
/// \file png_read.h
/// \brief Reads an 8-bit, non-interlaced PNG (grey, RGB or RGBA, as browsers write screenshots)
/// into RGB, for pixel checks in tests. zlib only.

#include <cstdint>
#include <string>
#include <vector>

namespace cutflow::test {

struct PngImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  ///< row-major from the top, 3 bytes a pixel
  std::string error;              ///< why it could not be read ("" when it was)
};

PngImage read_png(const std::string& path);

}  // namespace cutflow::test
