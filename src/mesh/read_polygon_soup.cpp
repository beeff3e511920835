// Reads a mesh file into a polygon soup: the bytes (gunzipped when gzip), the format by
// extension or by sniffing, then the reader of that format (read_obj/off/ply/stl.cpp).

#include "soup_text.h"

#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>

namespace cutflow::internal {

namespace {

std::string sniff_format(std::string_view data) {
  if (data.substr(0, 3) == "ply") return "ply";
  TextCursor c(data);
  std::string_view first = c.any_token(true);
  if (first.size() >= 3 && first.substr(first.size() - 3) == "OFF") return "off";
  if (lowercase(std::string(first)) == "solid") return "stl";
  if (first == "v" || first == "f" || first == "o" || first == "g" || first == "vn" ||
      first == "vt" || first == "mtllib" || first == "usemtl" || first == "s")
    return "obj";
  if (data.size() >= 84) {
    const auto* u = reinterpret_cast<const unsigned char*>(data.data());
    const std::uint64_t n = std::uint32_t(u[80]) | std::uint32_t(u[81]) << 8 |
                            std::uint32_t(u[82]) << 16 | std::uint32_t(u[83]) << 24;
    if (84 + 50 * n == data.size()) return "stl";
  }
  return "";
}

}  // namespace

std::string read_file_bytes(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw IoError(path + ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(path + ": cannot open file: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw IoError(path + ": read error");
  std::string bytes = std::move(ss).str();
  if (bytes.empty()) throw IoError(path + ": file is empty");
  return bytes;
}

std::string gunzip_bytes(const std::string& data, const std::string& name) {
  // A safety limit against decompression bombs; real meshes are far below it.
  const std::size_t kLimit = std::size_t(2) << 30;
  std::string out;
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) fail(name, "cannot initialise zlib");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(std::min<std::size_t>(data.size(), 1u << 30));
  std::size_t fed = zs.avail_in;
  std::vector<char> buf(1 << 16);
  int ret = Z_OK;
  for (;;) {
    zs.next_out = reinterpret_cast<Bytef*>(buf.data());
    zs.avail_out = static_cast<uInt>(buf.size());
    ret = inflate(&zs, Z_NO_FLUSH);
    if (ret == Z_NEED_DICT || ret == Z_DATA_ERROR || ret == Z_MEM_ERROR || ret == Z_STREAM_ERROR) {
      inflateEnd(&zs);
      fail(name, "corrupt gzip data");
    }
    out.append(buf.data(), buf.size() - zs.avail_out);
    if (out.size() > kLimit) {
      inflateEnd(&zs);
      fail(name, "gzip data inflates beyond the 2 GiB limit");
    }
    if (zs.avail_in == 0 && fed < data.size()) {  // feed the next chunk of a huge input
      const std::size_t chunk = std::min<std::size_t>(data.size() - fed, 1u << 30);
      zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data() + fed));
      zs.avail_in = static_cast<uInt>(chunk);
      fed += chunk;
    }
    if (ret == Z_STREAM_END) {
      // Concatenated gzip members are legal; stop at the end of input.
      if (zs.avail_in == 0) break;
      if (inflateReset(&zs) != Z_OK) break;
      continue;
    }
    if (ret == Z_BUF_ERROR || (zs.avail_in == 0 && zs.avail_out != 0)) {
      inflateEnd(&zs);
      fail(name, "truncated gzip stream (ends after " + std::to_string(out.size()) +
                     " decompressed bytes)");
    }
  }
  inflateEnd(&zs);
  if (out.empty()) fail(name, "gzip stream decompresses to nothing");
  return out;
}

PolygonSoup parse_polygon_soup(const std::string& bytes, const std::string& ext,
                               const std::string& name,
                               const std::vector<std::string>& vertex_properties) {
  std::string format = ext;
  if (format != "obj" && format != "off" && format != "ply" && format != "stl")
    format = sniff_format(bytes);
  std::string_view data(bytes);
  PolygonSoup soup;
  if (format == "obj")
    soup = read_obj(data, name);
  else if (format == "off")
    soup = read_off(data, name);
  else if (format == "ply")
    soup = read_ply(data, name, vertex_properties);
  else if (format == "stl")
    soup = read_stl(data, name);
  else
    fail(name, "unrecognised mesh format (expected OBJ, OFF, PLY or STL)");
  if (soup.polygons.empty()) fail(name, "no faces found in " + format + " file");
  if (format != "ply" && !vertex_properties.empty())
    fail(name, "vertex property " + internal::quoted(vertex_properties.front()) +
                   " asked for, but the file is " + format + ", not PLY");
  return soup;
}

PolygonSoup read_polygon_soup(const std::string& path,
                              const std::vector<std::string>& vertex_properties) {
  std::string bytes = read_file_bytes(path);
  // The extension of the file name (not of a directory), with a trailing ".gz" dropped.
  std::string base = lowercase(path.substr(path.find_last_of('/') + 1));
  if (base.size() > 3 && base.compare(base.size() - 3, 3, ".gz") == 0) base.resize(base.size() - 3);
  const auto dot = base.find_last_of('.');
  const std::string ext = dot == std::string::npos ? "" : base.substr(dot + 1);
  const bool gz = bytes.size() >= 2 && static_cast<unsigned char>(bytes[0]) == 0x1f &&
                  static_cast<unsigned char>(bytes[1]) == 0x8b;
  if (gz) bytes = gunzip_bytes(bytes, path);
  PolygonSoup soup = parse_polygon_soup(bytes, ext, path, vertex_properties);
  if (gz) soup.format += ".gz";
  return soup;
}

}  // namespace cutflow::internal
