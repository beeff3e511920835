#include "support/png_read.h"

#include <zlib.h>

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace cutflow::test {

PngImage read_png(const std::string& path) {
  PngImage img;
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string png = ss.str();
  if (png.size() < 33 || png.compare(0, 8, std::string("\x89PNG\r\n\x1a\n", 8)) != 0) {
    img.error = path + ": not a PNG";
    return img;
  }
  auto be32 = [&](size_t i) {
    return (std::uint32_t(std::uint8_t(png[i])) << 24) |
           (std::uint32_t(std::uint8_t(png[i + 1])) << 16) |
           (std::uint32_t(std::uint8_t(png[i + 2])) << 8) | std::uint32_t(std::uint8_t(png[i + 3]));
  };
  int depth = 0, colour = 0, interlace = 0;
  std::string z;
  for (size_t at = 8; at + 12 <= png.size();) {
    const std::uint32_t len = be32(at);
    const std::string type = png.substr(at + 4, 4);
    if (at + 12 + len > png.size()) break;
    const std::string data = png.substr(at + 8, len);
    if (type == "IHDR" && len >= 13) {
      img.width = static_cast<int>(be32(at + 8));
      img.height = static_cast<int>(be32(at + 12));
      depth = std::uint8_t(data[8]), colour = std::uint8_t(data[9]),
      interlace = std::uint8_t(data[12]);
    } else if (type == "IDAT") {
      z += data;
    } else if (type == "IEND") {
      break;
    }
    at += 12 + len;
  }
  const int channels = colour == 0 ? 1 : colour == 2 ? 3 : colour == 4 ? 2 : colour == 6 ? 4 : 0;
  if (depth != 8 || channels == 0 || interlace != 0 || img.width <= 0 || img.height <= 0) {
    img.error = path + ": unsupported PNG (depth " + std::to_string(depth) + ", colour type " +
                std::to_string(colour) + ", interlace " + std::to_string(interlace) + ")";
    return img;
  }
  const size_t stride = static_cast<size_t>(img.width) * channels;
  std::string raw((stride + 1) * img.height, '\0');
  uLongf size = static_cast<uLongf>(raw.size());
  if (uncompress(reinterpret_cast<Bytef*>(&raw[0]), &size, reinterpret_cast<const Bytef*>(z.data()),
                 static_cast<uLong>(z.size())) != Z_OK ||
      size != raw.size()) {
    img.error = path + ": bad image data";
    return img;
  }
  std::vector<std::uint8_t> cur(stride), prev(stride, 0);
  img.rgb.resize(static_cast<size_t>(img.width) * img.height * 3);
  for (int y = 0; y < img.height; ++y) {
    const std::uint8_t* row = reinterpret_cast<const std::uint8_t*>(&raw[y * (stride + 1)]);
    const int filter = row[0];
    for (size_t i = 0; i < stride; ++i) {
      const int a = i >= static_cast<size_t>(channels) ? cur[i - channels] : 0, b = prev[i],
                c = i >= static_cast<size_t>(channels) ? prev[i - channels] : 0;
      int pred = 0;
      switch (filter) {
        case 1:
          pred = a;
          break;
        case 2:
          pred = b;
          break;
        case 3:
          pred = (a + b) / 2;
          break;
        case 4: {
          const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
          pred = pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
          break;
        }
        default:
          pred = 0;
      }
      cur[i] = static_cast<std::uint8_t>(row[1 + i] + pred);
    }
    for (int x = 0; x < img.width; ++x)
      for (int k = 0; k < 3; ++k)
        img.rgb[3 * (static_cast<size_t>(y) * img.width + x) + k] =
            cur[x * channels + (channels >= 3 ? k : 0)];
    prev.swap(cur);
  }
  return img;
}

}  // namespace cutflow::test
