// preview.png: a small software rasterizer (z-buffered triangles with Lambert shading, lines)
// and a PNG encoder on zlib.

#include "cutflow/flatten/write_preview.h"

#include "cutflow/core/atomic_file.h"
#include "cutflow/core/errors.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace cutflow {

namespace {

using Color = std::array<double, 3>;

// Well-separated hues (golden-ratio steps), moderately saturated.
Color chart_color(int i) {
  const double h = std::fmod(0.13 + 0.618033988749895 * i, 1.0) * 6.0;
  const double s = 0.55, v = 0.95;
  const int k = static_cast<int>(h) % 6;
  const double f = h - std::floor(h), p = v * (1 - s), q = v * (1 - s * f),
               t = v * (1 - s * (1 - f));
  switch (k) {
    case 0:
      return {v, t, p};
    case 1:
      return {q, v, p};
    case 2:
      return {p, v, t};
    case 3:
      return {p, q, v};
    case 4:
      return {t, p, v};
    default:
      return {v, p, q};
  }
}

struct Canvas {
  RgbImage img;
  std::vector<double> depth;  // larger = nearer
  void set(int x, int y, const Color& c) {
    if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
    std::uint8_t* p = &img.rgb[3 * (static_cast<size_t>(y) * img.width + x)];
    for (int k = 0; k < 3; ++k)
      p[k] = static_cast<std::uint8_t>(std::clamp(c[k], 0.0, 1.0) * 255.0 + 0.5);
  }
  // A filled triangle, screen coordinates with depth; depth test unless `flat`.
  void triangle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                const Color& col, bool flat) {
    const double x0 = std::floor(std::min({a.x(), b.x(), c.x()})),
                 x1 = std::ceil(std::max({a.x(), b.x(), c.x()}));
    const double y0 = std::floor(std::min({a.y(), b.y(), c.y()})),
                 y1 = std::ceil(std::max({a.y(), b.y(), c.y()}));
    const double area = (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
    if (std::abs(area) < 1e-12) return;
    for (int y = std::max(0, static_cast<int>(y0));
         y <= std::min(img.height - 1, static_cast<int>(y1)); ++y)
      for (int x = std::max(0, static_cast<int>(x0));
           x <= std::min(img.width - 1, static_cast<int>(x1)); ++x) {
        const double px = x + 0.5, py = y + 0.5;
        const double w0 = ((b.x() - px) * (c.y() - py) - (b.y() - py) * (c.x() - px)) / area;
        const double w1 = ((c.x() - px) * (a.y() - py) - (c.y() - py) * (a.x() - px)) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
        const double z = w0 * a.z() + w1 * b.z() + w2 * c.z();
        double& d = depth[static_cast<size_t>(y) * img.width + x];
        if (!flat && z < d) continue;
        d = z;
        set(x, y, col);
      }
  }
  // A line of the given width; with `depth_bias` ≥ 0 it is hidden behind nearer surfaces.
  void line(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Color& col, double width,
            double depth_bias) {
    const double len = std::max(std::abs(b.x() - a.x()), std::abs(b.y() - a.y()));
    const int steps = std::max(1, static_cast<int>(std::ceil(len * 2)));
    const int r = std::max(0, static_cast<int>(width / 2));
    for (int i = 0; i <= steps; ++i) {
      const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(i) / steps);
      for (int dy = -r; dy <= r; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          const int x = static_cast<int>(p.x()) + dx, y = static_cast<int>(p.y()) + dy;
          if (x < 0 || y < 0 || x >= img.width || y >= img.height) continue;
          if (depth_bias >= 0 && p.z() + depth_bias < depth[static_cast<size_t>(y) * img.width + x])
            continue;
          set(x, y, col);
        }
    }
  }
};

}  // namespace

std::array<double, 3> chart_color_rgb(int i) { return chart_color(i); }

RgbImage render_preview(const FlattenResult& result, int width, int height) {
  Canvas cv;
  cv.img.width = std::max(width, 2);
  cv.img.height = std::max(height, 1);
  cv.img.rgb.assign(static_cast<size_t>(cv.img.width) * cv.img.height * 3, 255);
  cv.depth.assign(static_cast<size_t>(cv.img.width) * cv.img.height,
                  -std::numeric_limits<double>::infinity());
  const int half = cv.img.width / 2;
  const double margin = 0.06 * std::min(half, cv.img.height);
  // Left: the mesh, turned 35° about the vertical and tipped 25° towards the viewer.
  const double yaw = 35 * M_PI / 180, pitch = 25 * M_PI / 180;
  Eigen::Matrix3d R = (Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()))
                          .toRotationMatrix();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const Chart& ch : result.charts)
    for (int v = 0; v < ch.disk.num_vertices(); ++v) {
      const Eigen::Vector3d q = R * ch.disk.V.row(v).transpose();
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  if (hi.x() >= lo.x()) {
    const double s = std::min((half - 2 * margin) / std::max(hi.x() - lo.x(), 1e-12),
                              (cv.img.height - 2 * margin) / std::max(hi.y() - lo.y(), 1e-12));
    const Eigen::Vector2d mid = 0.5 * (lo + hi).head<2>();
    auto screen = [&](const Eigen::Vector3d& x) {
      const Eigen::Vector3d q = R * x;
      return Eigen::Vector3d(0.5 * half + s * (q.x() - mid.x()),
                             0.5 * cv.img.height - s * (q.y() - mid.y()), s * q.z());
    };
    const Eigen::Vector3d light = Eigen::Vector3d(-0.3, 0.5, 1).normalized();
    for (size_t c = 0; c < result.charts.size(); ++c) {
      const Chart& ch = result.charts[c];
      const Color base = chart_color(static_cast<int>(c));
      for (int f = 0; f < ch.disk.num_faces(); ++f) {
        const Eigen::Vector3d a = ch.disk.V.row(ch.disk.F(f, 0)),
                              b = ch.disk.V.row(ch.disk.F(f, 1)),
                              d = ch.disk.V.row(ch.disk.F(f, 2));
        Eigen::Vector3d n = R * (b - a).cross(d - a);
        if (n.norm() == 0) continue;
        n.normalize();
        const double shade = 0.35 + 0.65 * std::abs(n.dot(light));
        cv.triangle(screen(a), screen(b), screen(d),
                    {base[0] * shade, base[1] * shade, base[2] * shade}, false);
      }
    }
    // Cut lines: every chart's boundary, where it is visible.
    const double lw = std::max(2.0, cv.img.height / 200.0);  // ≥ 3 px wide
    for (const Chart& ch : result.charts) {
      const size_t nb = ch.boundary.size();
      for (size_t i = 0; i < nb; ++i)
        cv.line(screen(ch.disk.V.row(ch.boundary[i])),
                screen(ch.disk.V.row(ch.boundary[(i + 1) % nb])), {0.6, 0.05, 0.05}, lw,
                0.01 * s * std::max((hi - lo).norm(), 1e-12));
    }
  }
  // Right: the pattern, panels filled in their colours and outlined.
  Eigen::Vector2d plo(1e300, 1e300), phi(-1e300, -1e300);
  for (const Chart& ch : result.charts)
    for (int v = 0; v < ch.uv.rows(); ++v) {
      plo = plo.cwiseMin(ch.uv.row(v).transpose());
      phi = phi.cwiseMax(ch.uv.row(v).transpose());
    }
  if (phi.x() >= plo.x()) {
    const double s = std::min((half - 2 * margin) / std::max(phi.x() - plo.x(), 1e-12),
                              (cv.img.height - 2 * margin) / std::max(phi.y() - plo.y(), 1e-12));
    const Eigen::Vector2d mid = 0.5 * (plo + phi);
    auto screen = [&](const Eigen::RowVector2d& p) {
      return Eigen::Vector3d(half + 0.5 * half + s * (p.x() - mid.x()),
                             0.5 * cv.img.height - s * (p.y() - mid.y()), 0);
    };
    for (size_t c = 0; c < result.charts.size(); ++c) {
      const Chart& ch = result.charts[c];
      Color col = chart_color(static_cast<int>(c));
      for (double& k : col) k = 0.35 + 0.65 * k;
      for (int f = 0; f < ch.disk.num_faces(); ++f)
        cv.triangle(screen(ch.uv.row(ch.disk.F(f, 0))), screen(ch.uv.row(ch.disk.F(f, 1))),
                    screen(ch.uv.row(ch.disk.F(f, 2))), col, true);
      const size_t nb = ch.boundary.size();
      for (size_t i = 0; i < nb; ++i)
        cv.line(screen(ch.uv.row(ch.boundary[i])), screen(ch.uv.row(ch.boundary[(i + 1) % nb])),
                {0.1, 0.1, 0.1}, 1, -1);
    }
  }
  // A thin divider between the two views.
  for (int y = 0; y < cv.img.height; ++y) cv.set(half, y, {0.85, 0.85, 0.85});
  return cv.img;
}

void write_png(const std::string& path, const RgbImage& image) {
  auto be32 = [](std::string& out, std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) out += static_cast<char>((v >> s) & 0xff);
  };
  auto chunk = [&](std::string& out, const char* type, const std::string& data) {
    be32(out, static_cast<std::uint32_t>(data.size()));
    const std::string body = std::string(type, 4) + data;
    out += body;
    be32(out, static_cast<std::uint32_t>(crc32(0L, reinterpret_cast<const Bytef*>(body.data()),
                                               static_cast<uInt>(body.size()))));
  };
  std::string ihdr;
  be32(ihdr, static_cast<std::uint32_t>(image.width));
  be32(ihdr, static_cast<std::uint32_t>(image.height));
  ihdr +=
      std::string("\x08\x02\x00\x00\x00", 5);  // 8-bit RGB, deflate, no filter method, no interlace
  // Each row starts with filter type 0 (none).
  std::string raw;
  raw.reserve(static_cast<size_t>(image.height) * (3 * image.width + 1));
  for (int y = 0; y < image.height; ++y) {
    raw += '\0';
    raw.append(reinterpret_cast<const char*>(&image.rgb[3 * static_cast<size_t>(y) * image.width]),
               3 * static_cast<size_t>(image.width));
  }
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string z(size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(&z[0]), &size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), 6) != Z_OK)
    throw IoError(path + ": PNG compression failed");
  z.resize(size);
  std::string png("\x89PNG\r\n\x1a\n", 8);
  chunk(png, "IHDR", ihdr);
  chunk(png, "IDAT", z);
  chunk(png, "IEND", "");
  write_file_atomically(path, png);
}

void write_preview_png(const std::string& path, const FlattenResult& result, int width,
                       int height) {
  write_png(path, render_preview(result, width, height));
}

}  // namespace cutflow
