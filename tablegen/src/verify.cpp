#include <snapmc/tablegen/verify.hpp>

#include <snapmc/hull/convex_hull.hpp>

#include "patch_geometry.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/intersections.h>

#include <fmt/format.h>
#include <snapmc/core/threads.hpp>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <set>

namespace snapmc::tablegen {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using hull::IPoint;
__extension__ typedef __int128 I128;

K::Point_3 cg(const IPoint& p) {
  return {static_cast<double>(p[0]), static_cast<double>(p[1]), static_cast<double>(p[2])};
}

bool collinear128(const std::array<I128, 3>& a, const std::array<I128, 3>& b, const std::array<I128, 3>& c) {
  const I128 ux = b[0] - a[0], uy = b[1] - a[1], uz = b[2] - a[2];
  const I128 vx = c[0] - a[0], vy = c[1] - a[1], vz = c[2] - a[2];
  return uy * vz - uz * vy == 0 && uz * vx - ux * vz == 0 && ux * vy - uy * vx == 0;
}

using UEdge = std::pair<int, int>;  // iso-vertex ids (ternary numbering), first < second
UEdge uedge(int a, int b) { return {std::min(a, b), std::max(a, b)}; }

struct Checker {
  const IsoTable& table;
  const detail::CellGeometry geo;
  const VerifyOptions& opt;
  int n;
  std::vector<int> ternary_id;  // table iso-vertex id -> ternary numbering id

  Checker(const IsoTable& t, const VerifyOptions& o) : table(t), geo(t.cell), opt(o), n(t.cell.num_vertices()) {
    for (const auto& iv : t.iso_vertices) ternary_id.push_back(iv.kind == IsoVertex::Kind::Vertex ? iv.index : n + iv.index);
  }

  // Do two iso-vertices lie on a common cell edge?
  bool on_common_cell_edge(int a, int b) const {
    if (a >= n && b >= n) return a == b;
    if (a < n && b < n) return table.cell.edge_index(a, b) >= 0;
    const int v = a < n ? a : b;
    const auto& e = table.cell.edges[static_cast<std::size_t>((a < n ? b : a) - n)];
    return e[0] == v || e[1] == v;
  }

  void check(std::size_t entry, std::vector<VerifyIssue>& out, std::size_t& tri_count, std::mt19937_64& rng) const {
    const auto labels = entry_labels(table.labels, entry, n);
    const auto add = [&](const char* check, std::string msg) { out.push_back({entry, check, std::move(msg)}); };
    const auto tris_raw = table.entry(entry);
    tri_count += tris_raw.size();
    const auto label_of = [&](int v) { return labels[static_cast<std::size_t>(v)]; };
    const auto bipolar_edge = [&](int e) {
      const auto [a, b] = table.cell.edges[static_cast<std::size_t>(e)];
      return bipolar(label_of(a), label_of(b));
    };
    // ---- ids
    std::vector<std::array<int, 3>> tris;
    for (const auto& t : tris_raw) {
      std::array<int, 3> tt{};
      for (int k = 0; k < 3; ++k) {
        if (t[static_cast<std::size_t>(k)] >= ternary_id.size()) {
          add("ids", fmt::format("iso-vertex id {} out of range", t[static_cast<std::size_t>(k)]));
          return;
        }
        tt[static_cast<std::size_t>(k)] = ternary_id[t[static_cast<std::size_t>(k)]];
      }
      for (int id : tt) {
        if (id < n && label_of(id) != Label::Zero) {
          add("ids", fmt::format("iso-vertex on cell vertex {} which is not '='", id));
          return;
        }
        if (id >= n && !bipolar_edge(id - n)) {
          add("ids", fmt::format("iso-vertex on cell edge {} which is not bipolar", id - n));
          return;
        }
      }
      tris.push_back(tt);
    }
    const auto& P = geo.iso_position;
    const auto pos = [&](int id) -> const IPoint& { return P[static_cast<std::size_t>(id)]; };
    // ---- degenerate
    std::uniform_int_distribution<int> kd(1, 1023);
    for (const auto& t : tris) {
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
        add("degenerate", fmt::format("triangle ({} {} {}) repeats an iso-vertex", t[0], t[1], t[2]));
        continue;
      }
      if (hull::collinear(pos(t[0]), pos(t[1]), pos(t[2]))) {
        add("degenerate", fmt::format("triangle ({} {} {}) has zero area", t[0], t[1], t[2]));
        continue;
      }
      for (int trial = 0; trial < opt.random_positions; ++trial) {
        std::array<std::array<I128, 3>, 3> q{};
        for (int k = 0; k < 3; ++k) {
          const int id = t[static_cast<std::size_t>(k)];
          const int f = trial == 0 ? 1 : (trial == 1 ? 1023 : kd(rng));  // near both ends first
          for (int a = 0; a < 3; ++a) {
            if (id < n) {
              q[static_cast<std::size_t>(k)][static_cast<std::size_t>(a)] = I128{1024} * table.cell.vertices[static_cast<std::size_t>(id)][static_cast<std::size_t>(a)];
            } else {
              const auto [u, v] = table.cell.edges[static_cast<std::size_t>(id - n)];
              const I128 pu = table.cell.vertices[static_cast<std::size_t>(u)][static_cast<std::size_t>(a)];
              const I128 pv = table.cell.vertices[static_cast<std::size_t>(v)][static_cast<std::size_t>(a)];
              const int ff = (k == 1 && trial < 2) ? 1024 - f : f;  // mix directions at the ends
              q[static_cast<std::size_t>(k)][static_cast<std::size_t>(a)] = pu * (1024 - ff) + pv * ff;
            }
          }
        }
        if (collinear128(q[0], q[1], q[2])) {
          add("degenerate", fmt::format("triangle ({} {} {}) becomes degenerate when its edge vertices move", t[0], t[1], t[2]));
          break;
        }
      }
    }
    // ---- closed + orientation agreement
    std::map<UEdge, std::vector<std::pair<int, int>>> edge_use;  // edge -> directed uses
    for (const auto& t : tris)
      for (int k = 0; k < 3; ++k) {
        const int a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
        edge_use[uedge(a, b)].push_back({a, b});
      }
    const auto common_facets = [&](int a, int b) { return geo.iso_facets[static_cast<std::size_t>(a)] & geo.iso_facets[static_cast<std::size_t>(b)]; };
    std::set<UEdge> boundary;
    for (const auto& [e, uses] : edge_use) {
      if (uses.size() > 2) add("closed", fmt::format("patch edge ({} {}) is in {} triangles", e.first, e.second, uses.size()));
      else if (uses.size() == 1) {
        if (common_facets(e.first, e.second) == 0)
          add("closed", fmt::format("patch edge ({} {}) inside the cell has only one triangle", e.first, e.second));
        boundary.insert(e);
      } else if (uses[0] == uses[1]) {
        add("orientation", fmt::format("triangles on patch edge ({} {}) disagree in orientation", e.first, e.second));
      }
    }
    // ---- orientation: W behind every triangle, some '-' vertex in front
    const std::vector<int> w = detail::w_set(geo, labels);
    const int front = table.orientation == Orientation::TowardNegative ? 1 : -1;
    for (const auto& t : tris) {
      bool bad = false;
      for (int id : w)
        if (hull::orientation(pos(t[0]), pos(t[1]), pos(t[2]), pos(id)) == front) bad = true;
      bool some_neg = false;
      for (int v = 0; v < n; ++v)
        if (label_of(v) == Label::Neg && hull::orientation(pos(t[0]), pos(t[1]), pos(t[2]), pos(v)) == front) some_neg = true;
      if (bad || !some_neg)
        add("orientation", fmt::format("triangle ({} {} {}) does not face the {} side", t[0], t[1], t[2],
                                       front == 1 ? "'-'" : "'+'"));
    }
    // ---- separation
    std::set<int> used;
    for (const auto& t : tris) used.insert(t.begin(), t.end());
    for (int e = 0; e < table.cell.num_edges(); ++e)
      if (bipolar_edge(e) && !used.count(n + e)) add("separation", fmt::format("bipolar edge {} carries no patch vertex", e));
    for (int p = 0; p < n; ++p) {
      if (label_of(p) != Label::Pos) continue;
      for (int q = 0; q < n; ++q) {
        if (label_of(q) != Label::Neg) continue;
        const K::Segment_3 s(cg(pos(p)), cg(pos(q)));
        bool hit = false;
        for (const auto& t : tris)
          if (CGAL::do_intersect(s, K::Triangle_3(cg(pos(t[0])), cg(pos(t[1])), cg(pos(t[2]))))) {
            hit = true;
            break;
          }
        if (!hit) add("separation", fmt::format("segment from '+' vertex {} to '-' vertex {} misses the patch", p, q));
      }
    }
    // ---- facet consistency
    for (int f = 0; f < table.cell.num_facets(); ++f) {
      const std::uint64_t bit = std::uint64_t{1} << f;
      std::set<UEdge> actual;
      for (const auto& e : boundary)
        if ((common_facets(e.first, e.second) & bit) && !on_common_cell_edge(e.first, e.second)) actual.insert(e);
      std::set<UEdge> expected;
      std::vector<int> wf;
      for (int id : w)
        if (geo.iso_facets[static_cast<std::size_t>(id)] & bit) wf.push_back(id);
      if (wf.size() >= 3) {
        std::vector<IPoint> pts;
        for (int id : wf) pts.push_back(pos(id));
        const auto h = hull::convex_hull(pts);
        if (h.dimension == 2) {
          const auto& loop = h.facets[0];
          for (std::size_t i = 0; i < loop.size(); ++i) {
            const int a = wf[static_cast<std::size_t>(loop[i])], b = wf[static_cast<std::size_t>(loop[(i + 1) % loop.size()])];
            if (!on_common_cell_edge(a, b)) expected.insert(uedge(a, b));
          }
        }
      }
      if (actual != expected)
        add("facet", fmt::format("facet {}: {} patch boundary edges lie in it, its labels determine {}", f, actual.size(),
                                 expected.size()));
    }
  }
};

}  // namespace

std::string entry_label_string(Labels l, std::size_t entry, int num_vertices) {
  std::string s;
  for (auto lab : entry_labels(l, entry, num_vertices)) s += lab == Label::Neg ? '-' : (lab == Label::Zero ? '=' : '+');
  return s;
}

VerifyReport verify_table(const IsoTable& table, const VerifyOptions& options) {
  VerifyReport report;
  const int n = table.cell.num_vertices();
  const std::size_t expected = num_entries(table.labels, n);
  if (table.num_entries() != expected) {
    report.issues.push_back({0, "table", fmt::format("{} entries, a {} table of a {}-vertex cell has {}", table.num_entries(),
                                                     table.labels == Labels::Ternary ? "ternary" : "binary", n, expected)});
    report.failing_entries = 1;
    return report;
  }
  for (const auto& iv : table.iso_vertices)
    if ((iv.kind == IsoVertex::Kind::Vertex && (iv.index < 0 || iv.index >= n)) ||
        (iv.kind == IsoVertex::Kind::Edge && (iv.index < 0 || iv.index >= table.cell.num_edges()))) {
      report.issues.push_back({0, "table", "iso-vertex refers to a missing cell vertex or edge"});
      report.failing_entries = 1;
      return report;
    }
  const Checker checker(table, options);
  std::vector<std::vector<VerifyIssue>> per(expected);
  std::vector<std::size_t> tri_counts(expected, 0);
  const auto run = [&] {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, expected, 32), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t e = r.begin(); e != r.end(); ++e) {
        std::mt19937_64 rng(options.seed * 0x9E3779B97F4A7C15ull + e);  // per entry: thread-independent
        checker.check(e, per[e], tri_counts[e], rng);
      }
    });
  };
  with_threads(options.threads, run);
  report.entries_checked = expected;
  for (std::size_t e = 0; e < expected; ++e) {
    report.triangles_checked += tri_counts[e];
    if (!per[e].empty()) ++report.failing_entries;
    for (auto& i : per[e])
      if (report.issues.size() < options.max_issues) report.issues.push_back(std::move(i));
  }
  return report;
}

}  // namespace snapmc::tablegen
