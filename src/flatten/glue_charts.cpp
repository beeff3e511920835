#include "cutflow/flatten/glue_charts.h"

#include "cutflow/core/errors.h"
#include "cutflow/flatten/distortion_metrics.h"
#include "cutflow/flatten/flatten_cut.h"
#include "cutflow/geometry/topology.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <tuple>
#include <unordered_map>
#include <unordered_set>

namespace cutflow {

namespace {

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(std::min(a, b)) << 32) |
         static_cast<std::uint32_t>(std::max(a, b));
}

std::uint64_t directed_key(int a, int b) {
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

Eigen::MatrixXd corners_of(const TriangleMesh& tm, const Eigen::MatrixX2d& uv) {
  Eigen::MatrixXd c(3 * tm.num_faces(), 2);
  for (int f = 0; f < tm.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) c.row(3 * f + k) = uv.row(tm.F(f, k));
  return c;
}

// A chart of the current pattern: the Chart, a unique id (for the cache) and its energy
// Σ A3 · SD (symmetric_dirichlet_mean × area_3d).
struct Node {
  Chart chart;
  int uid = 0;
  bool alive = true;
  double energy = 0;
};

double energy_of(const Chart& c) { return c.metrics.symmetric_dirichlet_mean * c.metrics.area_3d; }

// One glue (b ≠ a) or zip (b == a): disk vertex pairs (kept vertex of a, vertex of b merged into
// it; for a zip both of a).
struct Gluing {
  int a = -1, b = -1;
  std::vector<std::pair<int, int>> pairs;
  int edges = 0;
  double length = 0, extra_length = 0;
};

// The evaluated union of a gluing (ok false: not a disk, or no injective map).
struct Evaluated {
  bool ok = false;
  std::shared_ptr<Chart> chart;
  double energy = 0;
};

// The union mesh of a gluing: vertices of a (compacted for a zip), then b's unpaired ones.
// False if it is not a disk (a face with a repeated corner, a directed edge twice, χ ≠ 1, more
// than one boundary loop or a pinched one).
bool build_union(const Chart& A, const Chart* B, const Gluing& g, TriangleMesh& tm,
                 std::vector<int>& v2c, std::vector<int>& f2c) {
  const int na = A.disk.num_vertices();
  std::vector<int> map_a(na), map_b;
  std::iota(map_a.begin(), map_a.end(), 0);
  int nv = na;
  if (!B) {
    std::vector<int> into(na, -1);
    for (const auto& [keep, drop] : g.pairs) into[drop] = keep;
    for (const auto& [keep, drop] : g.pairs)
      if (into[keep] >= 0) return false;  // a chain: the pairs overlap
    nv = 0;
    for (int v = 0; v < na; ++v)
      if (into[v] < 0) map_a[v] = nv++;
    for (int v = 0; v < na; ++v)
      if (into[v] >= 0) map_a[v] = map_a[into[v]];
  } else {
    map_b.assign(B->disk.num_vertices(), -1);
    for (const auto& [va, vb] : g.pairs) map_b[vb] = va;
    for (int& m : map_b)
      if (m < 0) m = nv++;
  }
  tm.V.resize(nv, 3);
  v2c.assign(nv, -1);
  for (int v = 0; v < na; ++v) {
    tm.V.row(map_a[v]) = A.disk.V.row(v);
    if (v2c[map_a[v]] < 0) v2c[map_a[v]] = A.vertex_to_cut[v];
  }
  const int nfa = A.disk.num_faces(), nfb = B ? B->disk.num_faces() : 0;
  tm.F.resize(nfa + nfb, 3);
  f2c.clear();
  for (int f = 0; f < nfa; ++f) {
    for (int k = 0; k < 3; ++k) tm.F(f, k) = map_a[A.disk.F(f, k)];
    f2c.push_back(A.face_to_cut[f]);
  }
  if (B) {
    for (int v = 0; v < B->disk.num_vertices(); ++v) {
      if (v2c[map_b[v]] < 0) {
        tm.V.row(map_b[v]) = B->disk.V.row(v);
        v2c[map_b[v]] = B->vertex_to_cut[v];
      }
    }
    for (int f = 0; f < nfb; ++f) {
      for (int k = 0; k < 3; ++k) tm.F(nfa + f, k) = map_b[B->disk.F(f, k)];
      f2c.push_back(B->face_to_cut[f]);
    }
  }
  std::unordered_set<std::uint64_t> directed;
  for (int f = 0; f < tm.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int p = tm.F(f, k), q = tm.F(f, (k + 1) % 3);
      if (p == q) return false;
      if (!directed.insert(directed_key(p, q)).second) return false;
    }
  }
  if (euler_characteristic(tm) != 1) return false;
  try {
    const auto loops = boundary_loops(tm);
    if (loops.size() != 1) return false;
  } catch (const Error&) {
    return false;
  }
  return true;
}

// Flattens the union of a gluing: flatten_disk()'s injective map, then isometric_map(). The
// Chart's fields are filled as flatten_cut() fills them for an isometric chart.
Evaluated evaluate(const Chart& A, const Chart* B, const Gluing& g, const GlueChartsOptions& o,
                   const std::function<bool(int, int)>& is_extra_edge) {
  Evaluated out;
  auto c = std::make_shared<Chart>();
  if (!build_union(A, B, g, c->disk, c->vertex_to_cut, c->face_to_cut)) return out;
  FlattenDiskResult flat;
  try {
    flat = flatten_disk(c->disk, o.start);
  } catch (const Error&) {
    return out;
  }
  if (flat.flipped_triangles > 0 || !flat.boundary_simple) return out;
  IsometricMapResult iso;
  try {
    iso = isometric_map(c->disk, flat.uv, flat.boundary, o.isometric);
  } catch (const Error&) {
    return out;
  }
  if (!iso.started) return out;
  Chart& ch = *c;
  ch.side = A.side;
  ch.patch = A.patch;
  ch.uv = std::move(iso.uv);
  ch.boundary = flat.boundary;
  ch.method = flat.method;
  ch.isometric = true;
  ch.isometric_iterations = iso.iterations;
  ch.isometric_note = iso.note;
  ch.conformal_metrics = distortion_metrics(ch.disk, corners_of(ch.disk, flat.uv));
  ch.metrics = distortion_metrics(ch.disk, corners_of(ch.disk, ch.uv));
  ch.flipped_triangles = ch.metrics.flipped_triangles;
  ch.harmonic_flipped_triangles = flat.harmonic_flipped_triangles;
  ch.harmonic_boundary_simple = flat.harmonic_boundary_simple;
  ch.closure_error = flat.closure_error;
  ch.max_angle_change = flat.max_angle_change;
  ch.discrete_conformal = flat.discrete_conformal;
  ch.discrete_mean_abs_log_area = flat.discrete_mean_abs_log_area;
  const size_t nb = ch.boundary.size();
  Eigen::MatrixX2d polygon(nb, 2);
  for (size_t i = 0; i < nb; ++i)
    polygon.row(static_cast<Eigen::Index>(i)) = ch.uv.row(ch.boundary[i]);
  ch.boundary_simple = polygon_is_simple(polygon);
  if (ch.flipped_triangles > 0 || !ch.boundary_simple) return out;
  for (size_t i = 0; i < nb; ++i) {
    const int u = ch.boundary[i], w = ch.boundary[(i + 1) % nb];
    const double l = (ch.disk.V.row(u) - ch.disk.V.row(w)).norm();
    ch.boundary_length += l;
    if (l > 0)
      ch.boundary_length_error = std::max(ch.boundary_length_error,
                                          std::abs((ch.uv.row(u) - ch.uv.row(w)).norm() - l) / l);
    if (is_extra_edge && is_extra_edge(ch.vertex_to_cut[u], ch.vertex_to_cut[w]))
      ch.extra_cut_length += 0.5 * l;
  }
  ch.glued_from = A.glued_from;
  if (B) ch.glued_from.insert(ch.glued_from.end(), B->glued_from.begin(), B->glued_from.end());
  std::sort(ch.glued_from.begin(), ch.glued_from.end());
  ch.glued_length = A.glued_length + (B ? B->glued_length : 0.0) + g.length;
  out.ok = true;
  out.energy = energy_of(ch);
  out.chart = std::move(c);
  return out;
}

// A boundary edge of a chart: position i of its loop, edge (loop[i], loop[i+1]).
struct SideRef {
  int node = -1, pos = -1;
  bool operator==(const SideRef& o) const { return node == o.node && pos == o.pos; }
};

// A family of gluings: a run of `edges` consecutive edges of node a from position i paired with
// node b's edges from position q backwards (b ≠ a), or a slit of node a with its tip at loop
// position i, `edges` pairs deep (b == a). Its members are the parts tried (whole first).
struct Family {
  int a = -1, b = -1, i = 0, q = 0, edges = 0;
};

}  // namespace

GlueChartsResult glue_charts(std::vector<Chart>& charts, const GlueChartsOptions& options,
                             const std::function<bool(int, int)>& is_extra_edge) {
  CUTFLOW_CHECK(options.max_symmetric_dirichlet > 4,
                "glue_charts: max_symmetric_dirichlet must be > 4");
  GlueChartsResult res;
  const GlueChartsOptions& opt = options;
  std::vector<Node> nodes;
  double area = 0, energy = 0;
  for (size_t c = 0; c < charts.size(); ++c) {
    Node n;
    n.chart = std::move(charts[c]);
    if (n.chart.glued_from.empty()) n.chart.glued_from = {static_cast<int>(c)};
    n.uid = static_cast<int>(c);
    n.energy = energy_of(n.chart);
    area += n.chart.metrics.area_3d;
    energy += n.energy;
    nodes.push_back(std::move(n));
  }
  int next_uid = static_cast<int>(nodes.size());
  res.symmetric_dirichlet_before = area > 0 ? energy / area : 4.0;
  const double budget = opt.max_symmetric_dirichlet * area;
  // Cache: (uid a, uid b, start vertex of a, start vertex of b, edges) → the evaluated union.
  std::map<std::tuple<int, int, int, int, int>, Evaluated> cache;

  for (int round = 0; round < opt.max_rounds && area > 0; ++round) {
    // Sides of every boundary edge, by cut-mesh edge.
    std::unordered_map<std::uint64_t, std::vector<SideRef>> sides;
    for (size_t n = 0; n < nodes.size(); ++n) {
      if (!nodes[n].alive) continue;
      const Chart& c = nodes[n].chart;
      const int nb = static_cast<int>(c.boundary.size());
      for (int i = 0; i < nb; ++i)
        sides[edge_key(c.vertex_to_cut[c.boundary[i]], c.vertex_to_cut[c.boundary[(i + 1) % nb]])]
            .push_back({static_cast<int>(n), i});
    }
    auto partner = [&](int n, int i) -> SideRef {
      const Chart& c = nodes[n].chart;
      const int nb = static_cast<int>(c.boundary.size());
      i = ((i % nb) + nb) % nb;
      const auto& s = sides.at(
          edge_key(c.vertex_to_cut[c.boundary[i]], c.vertex_to_cut[c.boundary[(i + 1) % nb]]));
      if (s.size() != 2) return {};
      return s[0] == SideRef{n, i} ? s[1] : s[0];
    };
    auto loop_size = [&](int n) { return static_cast<int>(nodes[n].chart.boundary.size()); };
    auto mod = [](int i, int m) { return ((i % m) + m) % m; };

    std::vector<Family> families;
    for (size_t na = 0; na < nodes.size(); ++na) {
      if (!nodes[na].alive) continue;
      const int a = static_cast<int>(na), n_a = loop_size(a);
      // A run that goes all the way round a (a lies inside one other chart) has no start: it
      // is taken from position 0.
      bool wraps = true;
      for (int j = 0; j < n_a && wraps; ++j) {
        const SideRef s = partner(a, j), t = partner(a, j - 1), p0 = partner(a, 0);
        wraps = s.node >= 0 && s.node != a && s.node == p0.node && t.node == s.node &&
                t.pos == mod(s.pos + 1, loop_size(s.node));
      }
      for (int i = 0; i < n_a; ++i) {
        const SideRef p = partner(a, i);
        if (p.node < 0) continue;
        if (p.node == a) {
          // A slit's tip at loop vertex i: edges i−1 and i are the two sides of one cut edge.
          if (partner(a, i - 1) == SideRef{a, i}) {
            int depth = 0;
            while (2 * (depth + 1) + 3 <= n_a &&
                   partner(a, i - 1 - depth) == SideRef{a, mod(i + depth, n_a)})
              ++depth;
            if (depth > 0) families.push_back({a, a, i, i, depth});
          }
          continue;
        }
        if (p.node < a) continue;  // each run once, from its lower node
        const SideRef prev = partner(a, i - 1);
        const int n_b = loop_size(p.node);
        const bool continues = prev.node == p.node && prev.pos == mod(p.pos + 1, n_b);
        if (continues && !(wraps && i == 0)) continue;  // not a run's start
        int k = 0;
        while (k < n_a - 1 && k < n_b - 1 && n_a + n_b - 2 * (k + 1) >= 3) {
          const SideRef s = partner(a, i + k);
          if (!(s.node == p.node && s.pos == mod(p.pos - k, n_b))) break;
          ++k;
        }
        if (k > 0) families.push_back({a, p.node, i, p.pos, k});
      }
    }

    // The gluing of `m` edges from offset s of a family (for a zip s is ignored).
    auto member = [&](const Family& f, int s, int m) {
      Gluing g;
      g.a = f.a;
      g.b = f.b;
      g.edges = m;
      const Chart& A = nodes[f.a].chart;
      const Chart& B = nodes[f.b].chart;
      const int n_a = loop_size(f.a), n_b = loop_size(f.b);
      auto edge_len = [&](int pos) {
        const int u = A.boundary[mod(pos, n_a)], w = A.boundary[mod(pos + 1, n_a)];
        const double l = (A.disk.V.row(u) - A.disk.V.row(w)).norm();
        g.length += l;
        if (is_extra_edge && is_extra_edge(A.vertex_to_cut[u], A.vertex_to_cut[w]))
          g.extra_length += l;
      };
      if (f.a == f.b) {
        for (int j = 1; j <= m; ++j) {
          g.pairs.push_back({A.boundary[mod(f.i - j, n_a)], A.boundary[mod(f.i + j, n_a)]});
          edge_len(f.i - j);
        }
      } else {
        // a's vertex i+s+j ↔ b's vertex q+1−s−j, j = 0..m.
        for (int j = 0; j <= m; ++j)
          g.pairs.push_back(
              {A.boundary[mod(f.i + s + j, n_a)], B.boundary[mod(f.q + 1 - s - j, n_b)]});
        for (int j = 0; j < m; ++j) edge_len(f.i + s + j);
      }
      return g;
    };

    struct Pick {
      Gluing g;
      Evaluated* e = nullptr;
      double score = -std::numeric_limits<double>::infinity();
    } best;
    for (const Family& f : families) {
      std::vector<std::pair<int, int>> parts{{0, f.edges}};  // (offset, edges), longest first
      for (double fr : opt.fractions) {
        const int m = std::max(1, static_cast<int>(std::lround(fr * f.edges)));
        if (m >= f.edges) continue;
        parts.push_back({0, m});
        if (f.a != f.b) parts.push_back({f.edges - m, m});
      }
      for (const auto& [s, m] : parts) {
        Gluing g = member(f, s, m);
        const Node& na = nodes[f.a];
        const Node& nb = nodes[f.b];
        const auto key = std::make_tuple(na.uid, f.a == f.b ? -1 : nb.uid, g.pairs.front().first,
                                         g.pairs.front().second, m);
        auto it = cache.find(key);
        if (it == cache.end()) {
          ++res.trials;
          it = cache
                   .emplace(key, evaluate(na.chart, f.a == f.b ? nullptr : &nb.chart, g, opt,
                                          is_extra_edge))
                   .first;
        }
        Evaluated& e = it->second;
        if (!e.ok) continue;
        const double parts_energy = na.energy + (f.a == f.b ? 0.0 : nb.energy);
        const double after = energy - parts_energy + e.energy;
        if (after > budget) continue;
        const double added = (e.energy - parts_energy) / area;  // in SD units
        const double score =
            opt.score == GlueScore::Length ? g.length : g.length / std::max(added, 1e-9);
        if (score > best.score) {
          best.score = score;
          best.g = g;
          best.e = &e;
        }
        break;  // the longest part of a family that fits
      }
    }
    if (!best.e) break;

    // Apply: the union replaces a (at a's place), b dies.
    Node& na = nodes[best.g.a];
    GlueStep step;
    step.charts_a = na.chart.glued_from;
    if (best.g.b != best.g.a) {
      step.charts_b = nodes[best.g.b].chart.glued_from;
      nodes[best.g.b].alive = false;
      ++res.glues;
    } else {
      ++res.zips;
    }
    energy += best.e->energy - na.energy - (best.g.b != best.g.a ? nodes[best.g.b].energy : 0.0);
    na.chart = *best.e->chart;
    na.energy = best.e->energy;
    na.uid = next_uid++;
    step.edges = best.g.edges;
    step.length = best.g.length;
    step.symmetric_dirichlet = energy / area;
    double log_area = 0;
    for (const Node& n : nodes)
      if (n.alive)
        log_area += n.chart.metrics.area_distortion_mean_abs_log * n.chart.metrics.area_3d;
    step.mean_abs_log_area = log_area / area;
    res.glued_length += best.g.length;
    res.glued_extra_length += best.g.extra_length;
    res.steps.push_back(step);
    // Drop the cache entries of the charts that changed.
    for (auto it = cache.begin(); it != cache.end();) {
      const int ua = std::get<0>(it->first), ub = std::get<1>(it->first);
      bool stale = true;
      for (const Node& n : nodes)
        if (n.alive && n.uid == ua) stale = false;
      if (!stale && ub >= 0) {
        stale = true;
        for (const Node& n : nodes)
          if (n.alive && n.uid == ub) stale = false;
      }
      it = stale ? cache.erase(it) : std::next(it);
    }
  }
  res.symmetric_dirichlet_after = area > 0 ? energy / area : 4.0;

  // Charts in input order; one that was never glued keeps its Chart as it was.
  std::vector<std::pair<int, Chart*>> order;
  for (Node& n : nodes)
    if (n.alive) order.push_back({n.chart.glued_from.front(), &n.chart});
  std::sort(order.begin(), order.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<Chart> out;
  for (auto& [id, c] : order) {
    if (c->glued_from.size() == 1 && c->glued_length == 0) c->glued_from.clear();
    out.push_back(std::move(*c));
  }
  charts = std::move(out);
  return res;
}

}  // namespace cutflow
