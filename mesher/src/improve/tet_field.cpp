// The IsoField of an unstructured mesh (iso_field.hpp, unstructured_iso_field): the linear
// interpolant of a scalar point field over the mesh's tetrahedra (VTK type 10).
//
// Which cells are cells of the field: tetrahedra with four finite corner values and a volume
// clearly away from zero (|6V| > kFlat · L³, L the mean edge length). Both orientations are
// cells (a mirrored tet has the same linear interpolant). Every other cell — other types,
// flat tets, tets touching a NaN/Inf value — is invisible: locate() never returns it,
// contains() is false, evaluate() gives NaN, neighbours() is empty, cell_size() is 0.
//
// Built once, in O(cells), into flat arrays indexed by a dense tet *slot* (slot_of_cell maps an
// input cell id to its slot, cell_of_slot back); no query allocates (neighbours() only grows the
// caller's vector) or mutates, so every query is const and thread-safe:
//  1. per tet (parallel): corner 0, the barycentric gradients ∇λ1..3 (the rows of the inverse
//     edge matrix, as cross products over the determinant), the interpolant's constant gradient,
//     its value at corner 0, the mean edge length and the per-face tolerances of contains();
//  2. point → tets CSR (counts, prefix sums, fill in slot order, so lists are sorted);
//  3. face neighbours (parallel): the tets across the three faces at corner 0 are among corner
//     0's tets, the one across the fourth among corner 1's: two list scans per tet;
//  4. a uniform bucket grid over the tets' (slightly inflated) bounding boxes, ~1 bucket per tet,
//     CSR filled in slot order — the global fallback of locate();
//  5. local_size (parallel): per point the mean length of the tet edges at it (each edge once per
//     tet holding it), interpolated linearly in each tet — the length "near the isosurface" is
//     measured in, continuous across faces (a sliver's own edges can be twice its
//     neighbourhood's, so cell_size, its mean edge, is not).
// distance_within(p, r) searches from p's tet across faces (see there); its list of tets seen
// and a mark per tet are the one per-thread scratch a query keeps (re-made when a thread asks
// another field).
// locate(p, hint) walks from the hint through the face with the most negative barycentric
// coordinate, at most walk_limit steps; on a boundary face, a missing neighbour or the step
// limit it scans p's bucket (lowest slot first). Results never depend on the thread count.
#include "local_mesh.hpp"

#include <snapmc/core/huge_pages.hpp>
#include <snapmc/core/vtk_order.hpp>
#include <snapmc/mesher/iso_field.hpp>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace snapmc::mesher {
namespace {

using i64 = std::int64_t;
using slot_t = std::int32_t;  // tets are numbered by dense slots: at most 2^31 - 1 of them

/// THE tolerance of contains() (and so of locate()): p lies in tet c when, for every face i, its
/// signed distance to that face's plane is ≥ −kContainsTol · cell_size(c). It is a distance
/// relative to the tet's size, not a barycentric one, so that slivers (tiny heights, huge
/// barycentric gradients) get the same geometric slack as well-shaped tets: stored per face as a
/// bound on λᵢ, kContainsTol · L · |∇λᵢ|. 1e-9 covers the rounding of points computed on a shared
/// face (≈ ε·|p|) for coordinates up to ~10⁶ tet sizes from the origin, so a point on a face
/// shared by two tets belongs to both.
constexpr double kContainsTol = 1e-9;
/// A tet is flat (not a cell) when |6V| ≤ kFlat · L³ (a regular tet has 6V ≈ 0.71 L³).
constexpr double kFlat = 1e-12;
/// Bucket boxes are the tet's bounding box grown by kBucketMargin · L: far more than the
/// contains() slack (which can reach beyond the box near a needle-sharp corner, by the slack over
/// the sine of the corner's angle), so the bucket fallback finds what contains() accepts.
constexpr double kBucketMargin = 1e-6;

/// One cell of the field. λ₁..₃(p) = m · (p − o), λ₀ = 1 − λ₁ − λ₂ − λ₃.
struct Tet {
  Point3 o{};                                // corner 0
  std::array<std::array<double, 3>, 3> m{};  // rows ∇λ₁, ∇λ₂, ∇λ₃
  Point3 grad{};                             // ∇f, constant
  double f0 = 0;                             // f at corner 0
  std::array<double, 4> slack{};             // λᵢ ≥ −slack[i] ⇔ inside (see kContainsTol)
  double size = 0;                           // mean edge length
};

Point3 sub(const Point3& a, const Point3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Point3& a, const Point3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double norm(const Point3& a) { return std::sqrt(dot(a, a)); }
Point3 cross(const Point3& a, const Point3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

/// The tet of corners q and corner values f into t; false if it is not a cell of the field.
bool make_tet(const std::array<Point3, 4>& q, const std::array<double, 4>& f, Tet& t) {
  for (double v : f)
    if (!std::isfinite(v)) return false;
  const std::array<Point3, 3> e = {sub(q[1], q[0]), sub(q[2], q[0]), sub(q[3], q[0])};
  double L = norm(e[0]) + norm(e[1]) + norm(e[2]) + norm(sub(q[2], q[1])) + norm(sub(q[3], q[1])) +
             norm(sub(q[3], q[2]));
  L /= 6;
  const Point3 c0 = cross(e[1], e[2]), c1 = cross(e[2], e[0]), c2 = cross(e[0], e[1]);
  const double det = dot(e[0], c0);
  if (!(std::abs(det) > kFlat * L * L * L)) return false;  // also rejects NaN coordinates
  t.o = q[0];
  t.size = L;
  const std::array<Point3, 3> rows = {c0, c1, c2};
  Point3 g0{};  // ∇λ₀ = −Σ ∇λᵢ
  for (int r = 0; r < 3; ++r)
    for (int d = 0; d < 3; ++d) {
      t.m[r][d] = rows[r][d] / det;
      g0[d] -= t.m[r][d];
    }
  for (int d = 0; d < 3; ++d)
    t.grad[d] = (f[1] - f[0]) * t.m[0][d] + (f[2] - f[0]) * t.m[1][d] + (f[3] - f[0]) * t.m[2][d];
  t.f0 = f[0];
  t.slack[0] = kContainsTol * L * norm(g0);
  for (int r = 0; r < 3; ++r) t.slack[r + 1] = kContainsTol * L * norm(t.m[r]);
  return true;
}

std::array<double, 4> barycentric(const Tet& t, const Point3& p) {
  const Point3 d = sub(p, t.o);
  const double l1 = dot(t.m[0], d), l2 = dot(t.m[1], d), l3 = dot(t.m[2], d);
  return {1.0 - l1 - l2 - l3, l1, l2, l3};
}

bool inside(const Tet& t, const Point3& p) {
  const auto l = barycentric(t, p);
  return l[0] >= -t.slack[0] && l[1] >= -t.slack[1] && l[2] >= -t.slack[2] && l[3] >= -t.slack[3];
}

/// The scalar point field by name (empty: the first one-component field), checked.
const PointField& pick_field(const UnstructuredGrid& g, const std::string& name) {
  const std::string what = "unstructured_iso_field: ";
  std::string names;
  for (const auto& pf : g.point_fields)
    names += (names.empty() ? "" : ", ") + pf.name +
             (pf.components == 1 ? "" : " (" + std::to_string(pf.components) + " components)");
  if (names.empty()) names = "none";
  const PointField* field = nullptr;
  for (const auto& pf : g.point_fields)
    if (name.empty() ? pf.components == 1 : pf.name == name) {
      field = &pf;
      break;
    }
  if (!field)
    throw std::invalid_argument(what + (name.empty() ? "no scalar point field" : "no point field '" + name + "'") +
                                " (the grid has: " + names + ")");
  if (field->components != 1)
    throw std::invalid_argument(what + "point field '" + field->name + "' has " + std::to_string(field->components) +
                                " components, expected a scalar field (the grid has: " + names + ")");
  if (field->values.size() != g.num_points())
    throw std::invalid_argument(what + "point field '" + field->name + "' has " + std::to_string(field->values.size()) +
                                " values for the grid's " + std::to_string(g.num_points()) + " points");
  return *field;
}

/// Offsets consistent, every tetrahedron with 4 point ids in range.
void check_tets(const UnstructuredGrid& g) {
  const std::string what = "unstructured_iso_field: ";
  const std::size_t C = g.num_cells();
  if (g.num_points() >= (std::uint64_t{1} << 32))
    throw std::invalid_argument(what + "more than 2^32 points are not supported");
  if (g.offsets.size() != C + 1 || g.offsets.back() != static_cast<i64>(g.connectivity.size()))
    throw std::invalid_argument(what + "offsets must have num_cells()+1 entries ending at the connectivity size");
  for (std::size_t c = 0; c < C; ++c) {
    if (g.cell_types[c] != cells::kVtkTetra) continue;
    if (g.offsets[c + 1] - g.offsets[c] != 4 || g.offsets[c] < 0)
      throw std::invalid_argument(what + "tetrahedron " + std::to_string(c) + " has " +
                                  std::to_string(g.offsets[c + 1] - g.offsets[c]) + " point ids, expected 4");
    for (i64 i = g.offsets[c]; i < g.offsets[c + 1]; ++i) {
      const i64 id = g.connectivity[i];
      if (id < 0 || static_cast<std::size_t>(id) >= g.num_points())
        throw std::invalid_argument(what + "point id " + std::to_string(id) + " of tetrahedron " + std::to_string(c) +
                                    " out of range (" + std::to_string(g.num_points()) + " points)");
    }
  }
}

/// Counts in start[b + 1] (b = key), made prefix sums; fill(put) calls put(key, value) in order.
/// No copy of the offsets: each key's cursor is start[b], shifted back at the end.
template <class Each>
void fill_csr(std::vector<i64>& start, std::vector<slot_t>& items, std::size_t n, Each&& each) {
  for (std::size_t s = 0; s < n; ++s) each(s, [&](i64 b) { ++start[b + 1]; });
  for (std::size_t b = 0; b + 1 < start.size(); ++b) start[b + 1] += start[b];
  items.resize(static_cast<std::size_t>(start.back()));
  for (std::size_t s = 0; s < n; ++s) each(s, [&](i64 b) { items[start[b]++] = static_cast<slot_t>(s); });
  for (std::size_t b = start.size() - 1; b > 0; --b) start[b] = start[b - 1];
  start[0] = 0;
}

class TetField final : public IsoField {
 public:
  TetField(const UnstructuredGrid& g, const std::vector<double>& f, double iso);

  [[nodiscard]] double isovalue() const override { return iso_; }
  [[nodiscard]] std::int64_t locate(const Point3& p, std::int64_t hint) const override;
  void evaluate(std::int64_t cell, const Point3& p, double& value, Point3& gradient) const override;
  [[nodiscard]] bool contains(std::int64_t cell, const Point3& p) const override;
  void neighbours(std::int64_t cell, std::vector<std::int64_t>& out) const override;
  [[nodiscard]] FieldCells cells() const override { return FieldCells::kTetrahedra; }
  [[nodiscard]] double cell_size(std::int64_t cell) const override;
  [[nodiscard]] std::optional<double> distance_within(const Point3& p, std::int64_t cell, double radius) const override;
  [[nodiscard]] double local_size(std::int64_t cell, const Point3& p) const override;

 private:
  void build_tets(const std::vector<double>& f);
  void build_point_tets();
  void build_face_neighbours();
  void build_buckets();
  void build_point_sizes();
  [[nodiscard]] std::array<Point3, 2> bucket_box(std::size_t s) const;
  [[nodiscard]] i64 slot(i64 cell) const {
    return cell >= 0 && static_cast<std::size_t>(cell) < slot_of_cell_.size() ? slot_of_cell_[cell] : -1;
  }
  [[nodiscard]] const std::uint32_t* corners(i64 s) const { return tv_[s].data(); }
  [[nodiscard]] i64 walk(const Point3& p, i64 s) const;
  [[nodiscard]] double tet_distance2(i64 s, const Point3& p) const;
  [[nodiscard]] double iso_distance2(i64 s, const Point3& p) const;
  [[nodiscard]] i64 bucket_search(const Point3& p) const;

  const UnstructuredGrid& g_;
  const std::vector<double>& f_;  // the point field's values (in g_)
  std::vector<double> point_size_;  // per point: the mean length of the tet edges at it
  double iso_;
  std::vector<i64> slot_of_cell_;  // per input cell, its slot or -1
  std::vector<i64> cell_of_slot_;
  memory::Buffer<Tet> tets_;  // per slot (huge pages when big: fresh pages are slow here)
  std::size_t num_tets_ = 0;
  std::vector<std::array<std::uint32_t, 4>> tv_;  // per slot, its corners' point ids
  std::vector<std::array<slot_t, 4>> across_;     // per slot, the slot across the face opposite corner i, or -1
  std::vector<i64> pt_start_;                     // point → slots CSR
  std::vector<slot_t> pt_tets_;
  Point3 box_lo_{}, box_hi_{}, inv_step_{};
  std::array<i64, 3> dims_{};
  std::vector<i64> b_start_;  // bucket → slots CSR
  std::vector<slot_t> b_tets_;
  i64 walk_limit_ = 0;
};

TetField::TetField(const UnstructuredGrid& g, const std::vector<double>& f, double iso) : g_(g), f_(f), iso_(iso) {
  build_tets(f);
  build_point_tets();
  build_face_neighbours();
  build_buckets();
  build_point_sizes();
  walk_limit_ = 64 + 16 * static_cast<i64>(std::cbrt(static_cast<double>(num_tets_)));
}

/// Two passes, the tet computed twice: cheaper than a per-cell scratch array's fresh pages.
void TetField::build_tets(const std::vector<double>& f) {
  const std::size_t C = g_.num_cells();
  const auto compute = [&](std::size_t c, Tet& t) {
    std::array<Point3, 4> q;
    std::array<double, 4> v{};
    for (int k = 0; k < 4; ++k) {
      const auto id = static_cast<std::size_t>(g_.connectivity[g_.offsets[c] + k]);
      q[k] = g_.points[id];
      v[k] = f[id];
    }
    return make_tet(q, v, t);
  };
  slot_of_cell_.assign(C, -1);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, C, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    Tet t;
    for (std::size_t c = r.begin(); c != r.end(); ++c)
      if (g_.cell_types[c] == cells::kVtkTetra && compute(c, t)) slot_of_cell_[c] = 0;
  });
  for (std::size_t c = 0; c < C; ++c)
    if (slot_of_cell_[c] == 0) {
      slot_of_cell_[c] = static_cast<i64>(cell_of_slot_.size());
      cell_of_slot_.push_back(static_cast<i64>(c));
    }
  num_tets_ = cell_of_slot_.size();
  if (num_tets_ >= (std::size_t{1} << 31))
    throw std::invalid_argument("unstructured_iso_field: more than 2^31 - 1 tetrahedra are not supported");
  tets_.reset(num_tets_);
  tv_.resize(num_tets_);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, num_tets_, 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t s = r.begin(); s != r.end(); ++s) {
      const auto c = static_cast<std::size_t>(cell_of_slot_[s]);
      (void)compute(c, tets_[s]);
      for (int k = 0; k < 4; ++k) tv_[s][k] = static_cast<std::uint32_t>(g_.connectivity[g_.offsets[c] + k]);
    }
  });
}

void TetField::build_point_tets() {
  pt_start_.assign(g_.num_points() + 1, 0);
  fill_csr(pt_start_, pt_tets_, num_tets_, [&](std::size_t s, auto&& put) {
    for (int k = 0; k < 4; ++k) put(corners(static_cast<i64>(s))[k]);
  });
}

void TetField::build_face_neighbours() {
  across_.assign(num_tets_, {-1, -1, -1, -1});
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, num_tets_, 512), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t su = r.begin(); su != r.end(); ++su) {
      const std::uint32_t* v = corners(static_cast<i64>(su));
      // A tet of corner a's list sharing exactly three of our corners (a among them) lies across the
      // face opposite the one it misses; with only >= 0, only the face opposite corner `only`.
      const auto scan = [&](std::uint32_t a, int only) {
        for (i64 j = pt_start_[a]; j < pt_start_[a + 1]; ++j) {
          const slot_t t = pt_tets_[j];
          if (static_cast<std::size_t>(t) == su) continue;
          const std::uint32_t* w = corners(t);
          unsigned mask = 0;  // branch-free: these comparisons are unpredictable
          for (int k = 0; k < 4; ++k)
            mask |= static_cast<unsigned>((v[k] == w[0]) | (v[k] == w[1]) | (v[k] == w[2]) | (v[k] == w[3])) << k;
          const unsigned missing = mask ^ 0xfu;  // one bit: the corner opposite the shared face
          if (std::popcount(mask) != 3 || (only >= 0 && missing != 1u << only)) continue;
          auto& slot = across_[su][std::countr_zero(missing)];
          if (slot < 0) slot = t;  // the first in slot order (a non-manifold face has more)
        }
      };
      scan(v[0], -1);  // the faces opposite corners 1, 2, 3
      scan(v[1], 0);   // the face opposite corner 0
    }
  });
}

/// Tet s's bounding box, grown by kBucketMargin · its size.
std::array<Point3, 2> TetField::bucket_box(std::size_t s) const {
  const std::uint32_t* v = corners(static_cast<i64>(s));
  std::array<Point3, 2> b = {g_.points[v[0]], g_.points[v[0]]};
  for (int k = 1; k < 4; ++k)
    for (int d = 0; d < 3; ++d) {
      b[0][d] = std::min(b[0][d], g_.points[v[k]][d]);
      b[1][d] = std::max(b[1][d], g_.points[v[k]][d]);
    }
  for (int d = 0; d < 3; ++d) {
    b[0][d] -= kBucketMargin * tets_[s].size;
    b[1][d] += kBucketMargin * tets_[s].size;
  }
  return b;
}

void TetField::build_buckets() {
  const std::size_t S = num_tets_;
  dims_ = {1, 1, 1};
  b_start_.assign(2, 0);
  if (S == 0) return;
  constexpr double kBig = std::numeric_limits<double>::max();
  box_lo_ = {kBig, kBig, kBig};
  box_hi_ = {-kBig, -kBig, -kBig};
  for (std::size_t s = 0; s < S; ++s) {
    const auto b = bucket_box(s);
    for (int d = 0; d < 3; ++d) {
      box_lo_[d] = std::min(box_lo_[d], b[0][d]);
      box_hi_[d] = std::max(box_hi_[d], b[1][d]);
    }
  }
  const Point3 ext = sub(box_hi_, box_lo_);
  const double step = std::cbrt(ext[0] * ext[1] * ext[2] / static_cast<double>(S));
  for (int d = 0; d < 3; ++d) {
    dims_[d] = std::clamp<i64>(static_cast<i64>(std::ceil(ext[d] / step)), 1, 4 * static_cast<i64>(S) + 1);
    inv_step_[d] = static_cast<double>(dims_[d]) / ext[d];
  }
  const auto at = [&](double x, int d) {
    return std::clamp<i64>(static_cast<i64>((x - box_lo_[d]) * inv_step_[d]), 0, dims_[d] - 1);
  };
  const auto each_bucket = [&](std::size_t s, auto&& put) {
    const auto b = bucket_box(s);
    for (i64 k = at(b[0][2], 2); k <= at(b[1][2], 2); ++k)
      for (i64 j = at(b[0][1], 1); j <= at(b[1][1], 1); ++j)
        for (i64 i = at(b[0][0], 0); i <= at(b[1][0], 0); ++i) put(i + dims_[0] * (j + dims_[1] * k));
  };
  b_start_.assign(static_cast<std::size_t>(dims_[0] * dims_[1] * dims_[2]) + 1, 0);
  fill_csr(b_start_, b_tets_, S, each_bucket);
}

i64 TetField::walk(const Point3& p, i64 s) const {
  for (i64 step = 0; step < walk_limit_; ++step) {
    const Tet& t = tets_[s];
    const auto l = barycentric(t, p);
    int worst = -1;
    double most = 0;
    for (int i = 0; i < 4; ++i)
      if (l[i] < -t.slack[i] && (worst < 0 || l[i] < most)) {
        worst = i;
        most = l[i];
      }
    if (worst < 0) return s;
    s = across_[s][worst];
    if (s < 0) return -1;  // a boundary face (or a non-cell behind it): let the buckets decide
  }
  return -1;
}

i64 TetField::bucket_search(const Point3& p) const {
  if (num_tets_ == 0) return -1;
  std::array<i64, 3> b{};
  for (int d = 0; d < 3; ++d) {
    if (!(p[d] >= box_lo_[d] && p[d] <= box_hi_[d])) return -1;  // also NaN
    b[d] = std::min<i64>(static_cast<i64>((p[d] - box_lo_[d]) * inv_step_[d]), dims_[d] - 1);
  }
  const i64 id = b[0] + dims_[0] * (b[1] + dims_[1] * b[2]);
  for (i64 j = b_start_[id]; j < b_start_[id + 1]; ++j)
    if (inside(tets_[b_tets_[j]], p)) return b_tets_[j];
  return -1;
}

std::int64_t TetField::locate(const Point3& p, std::int64_t hint) const {
  if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) return -1;
  i64 s = slot(hint);
  if (s >= 0) s = walk(p, s);
  if (s < 0) s = bucket_search(p);
  return s < 0 ? -1 : cell_of_slot_[s];
}

void TetField::evaluate(std::int64_t cell, const Point3& p, double& value, Point3& gradient) const {
  const i64 s = slot(cell);
  if (s < 0) {
    value = std::numeric_limits<double>::quiet_NaN();
    gradient = {0, 0, 0};
    return;
  }
  const Tet& t = tets_[s];
  value = t.f0 + dot(t.grad, sub(p, t.o));
  gradient = t.grad;
}

bool TetField::contains(std::int64_t cell, const Point3& p) const {
  const i64 s = slot(cell);
  return s >= 0 && inside(tets_[s], p);
}

void TetField::neighbours(std::int64_t cell, std::vector<std::int64_t>& out) const {
  out.clear();
  const i64 s = slot(cell);
  if (s < 0) return;
  const std::uint32_t* v = corners(s);
  for (int k = 0; k < 4; ++k)
    for (i64 j = pt_start_[v[k]]; j < pt_start_[v[k] + 1]; ++j)
      if (pt_tets_[j] != s) out.push_back(cell_of_slot_[pt_tets_[j]]);
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

double TetField::cell_size(std::int64_t cell) const {
  const i64 s = slot(cell);
  return s < 0 ? 0.0 : tets_[s].size;
}

void TetField::build_point_sizes() {
  point_size_.assign(g_.num_points(), 0.0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, g_.num_points(), 1024), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t v = r.begin(); v != r.end(); ++v) {
      double sum = 0;
      i64 n = 0;
      for (i64 j = pt_start_[v]; j < pt_start_[v + 1]; ++j) {
        const std::uint32_t* c = corners(pt_tets_[j]);
        for (int k = 0; k < 4; ++k)
          if (c[k] != v) sum += norm(sub(g_.points[c[k]], g_.points[v])), ++n;
      }
      point_size_[v] = n ? sum / static_cast<double>(n) : 0.0;
    }
  });
}

/// A lower bound of the squared distance from p to tet s: to the farthest face plane p is
/// outside of (0 inside).
double TetField::tet_distance2(i64 s, const Point3& p) const {
  const Tet& t = tets_[s];
  const auto l = barycentric(t, p);
  double d = 0;
  for (int i = 0; i < 4; ++i)
    if (l[i] < 0) {
      const Point3 gi = i == 0 ? Point3{-t.m[0][0] - t.m[1][0] - t.m[2][0], -t.m[0][1] - t.m[1][1] - t.m[2][1],
                                        -t.m[0][2] - t.m[1][2] - t.m[2][2]}
                               : Point3{t.m[i - 1][0], t.m[i - 1][1], t.m[i - 1][2]};
      d = std::max(d, -l[i] / norm(gi));  // λᵢ / |∇λᵢ|: the signed distance to face i's plane
    }
  return d * d;
}

/// Squared distance from p to the isosurface piece in tet s: the polygon of the corners at the
/// isovalue and the crossings of its edges, the crossings placed as the mesher places them
/// (linear in the corner values); +inf if the tet has none. The polygon is convex with at most 4
/// points, so it is the union of the triangles of its point triples.
double TetField::iso_distance2(i64 s, const Point3& p) const {
  const std::uint32_t* v = corners(s);
  std::array<double, 4> d{};
  for (int k = 0; k < 4; ++k) d[k] = f_[v[k]] - iso_;
  std::array<Point3, 6> q{};
  int n = 0;
  for (int i = 0; i < 4; ++i) {
    if (d[i] == 0) q[n++] = g_.points[v[i]];
    for (int j = i + 1; j < 4; ++j) {
      if (!((d[i] < 0 && d[j] > 0) || (d[i] > 0 && d[j] < 0))) continue;
      const Point3 &a = g_.points[v[i]], &b = g_.points[v[j]];
      const double t = d[i] / (d[i] - d[j]);
      q[n++] = {a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])};
    }
  }
  double best = std::numeric_limits<double>::infinity();
  if (n == 0) return best;
  if (n == 1) return dot(sub(p, q[0]), sub(p, q[0]));
  if (n == 2) return improve_detail::point_triangle_distance2(p, q[0], q[1], q[1]);
  for (int a = 0; a < n; ++a)
    for (int b = a + 1; b < n; ++b)
      for (int c = b + 1; c < n; ++c) best = std::min(best, improve_detail::point_triangle_distance2(p, q[a], q[b], q[c]));
  return best;
}

/// From the tet holding p across faces to every tet nearer than the best piece so far (the
/// segment from p to its closest point crosses only such tets; where it leaves the domain, a
/// notch or a hole, the distance found may be larger: an upper bound). A tet whose piece's plane
/// is no nearer is crossed without measuring its piece.
std::optional<double> TetField::distance_within(const Point3& p, std::int64_t cell, double radius) const {
  const i64 s0 = slot(cell);
  if (s0 < 0) return std::nullopt;
  // Per thread: the tets seen (also the queue: [next, size) is still to visit) and a mark per tet
  // (this query's stamp), so a query costs what it visits.
  thread_local struct {
    const TetField* field = nullptr;
    std::vector<std::uint32_t> mark;
    std::uint32_t stamp = 0;
    std::vector<slot_t> seen;
  } scratch;
  auto& q = scratch;
  if (q.field != this || q.mark.size() != num_tets_ || ++q.stamp == 0) {
    q.field = this;
    q.mark.assign(num_tets_, 0);
    q.stamp = 1;
  }
  const auto visit = [&](slot_t s) {
    if (q.mark[s] == q.stamp) return;
    q.mark[s] = q.stamp;
    q.seen.push_back(s);
  };
  q.seen.clear();
  visit(static_cast<slot_t>(s0));
  double best2 = radius * radius;
  for (std::size_t next = 0; next < q.seen.size(); ++next) {
    const i64 s = q.seen[next];
    const double lower2 = tet_distance2(s, p);
    if (lower2 >= best2) continue;
    const Tet& t = tets_[s];
    const double r = t.f0 + dot(t.grad, sub(p, t.o)) - iso_, g2 = dot(t.grad, t.grad);
    if (g2 == 0 && r == 0) best2 = lower2;  // the whole tet is at the isovalue (its bound is the distance to it)
    else if (r * r < best2 * g2) best2 = std::min(best2, iso_distance2(s, p));
    for (const slot_t u : across_[s])
      if (u >= 0) visit(u);
  }
  return std::sqrt(best2);
}

double TetField::local_size(std::int64_t cell, const Point3& p) const {
  const i64 s = slot(cell);
  if (s < 0) return 0.0;
  const auto l = barycentric(tets_[s], p);
  const std::uint32_t* c = corners(s);
  double h = 0;
  for (int k = 0; k < 4; ++k) h += std::clamp(l[k], 0.0, 1.0) * point_size_[c[k]];
  const double w = std::clamp(l[0], 0.0, 1.0) + std::clamp(l[1], 0.0, 1.0) + std::clamp(l[2], 0.0, 1.0) + std::clamp(l[3], 0.0, 1.0);
  return h / w;
}

}  // namespace

std::unique_ptr<IsoField> unstructured_iso_field(const UnstructuredGrid& grid, const std::string& field, double isovalue) {
  if (!std::isfinite(isovalue))
    throw std::invalid_argument("unstructured_iso_field: the isovalue must be finite, got " + std::to_string(isovalue));
  if (grid.cell_types.size() + 1 != grid.offsets.size())
    throw std::invalid_argument("unstructured_iso_field: offsets must have num_cells()+1 entries");
  const PointField& f = pick_field(grid, field);
  check_tets(grid);
  return std::make_unique<TetField>(grid, f.values, isovalue);
}

}  // namespace snapmc::mesher
