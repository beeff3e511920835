#include "support/obj_uv_check.h"

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace cutflow::test {

ObjUvCounts obj_uv_counts(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot be read");
  std::vector<std::pair<double, double>> vt;
  ObjUvCounts c;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "vt") {
      double u = 0, v = 0;
      ls >> u >> v;
      vt.emplace_back(u, v);
    } else if (tag == "f") {
      ++c.faces;
      std::vector<long> t;
      std::string corner;
      while (ls >> corner) {
        const auto slash = corner.find('/');
        if (slash == std::string::npos || slash + 1 >= corner.size() || corner[slash + 1] == '/')
          break;
        t.push_back(std::stol(corner.substr(slash + 1)) - 1);
      }
      if (t.size() != 3) {
        ++c.faces_without_uv;
        continue;
      }
      for (long i : t)
        if (i < 0 || i >= static_cast<long>(vt.size()))
          throw std::runtime_error(path + ": face indexes a missing vt");
      const auto& [px, py] = vt[t[0]];
      const auto& [qx, qy] = vt[t[1]];
      const auto& [rx, ry] = vt[t[2]];
      if (!(0.5 * ((qx - px) * (ry - py) - (rx - px) * (qy - py)) > 0)) ++c.nonpositive_uv;
    }
  }
  return c;
}

}  // namespace cutflow::test
