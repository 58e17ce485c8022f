// grid_iso_field: the trilinear interpolant of a regular volume, one cell per grid cube, named by
// its lowest corner's linear vertex index. Cells with a NaN/Inf corner are not cells of the field.
#include <snapmc/mesher/iso_field.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <type_traits>
#include <variant>

namespace snapmc::mesher {

namespace {

template <class T>
class GridIsoField final : public IsoField {
 public:
  GridIsoField(const VolumeView& v, const T* data, double iso) : v_(v), data_(data), iso_(iso) {
    for (int a = 0; a < 3; ++a) n_[a] = v.dims[a];
  }

  [[nodiscard]] FieldCells cells() const override { return FieldCells::kGrid; }
  [[nodiscard]] double isovalue() const override { return iso_; }

  [[nodiscard]] std::int64_t locate(const Point3& p, std::int64_t hint) const override {
    // The Newton steps of the quality pass stay in or next to one cell: try the hint first.
    if (hint >= 0 && hint < (n_[0] - 1) * n_[1] * n_[2] && index(hint)[0] < n_[0] - 1 && index(hint)[1] < n_[1] - 1 &&
        finite_cell(hint) && contains(hint, p))
      return hint;
    std::array<std::int64_t, 3> ijk{};
    for (int a = 0; a < 3; ++a) {
      if (n_[a] < 2 || !std::isfinite(p[a])) return -1;
      const double u = std::floor((p[a] - v_.origin[a]) / v_.spacing[a]);
      if (!(u >= -1.0 && u <= static_cast<double>(n_[a]))) return -1;
      auto i = std::clamp(static_cast<std::int64_t>(u), std::int64_t{0}, n_[a] - 2);
      // The division may round across a cell face: settle on the world coordinates contains() uses.
      if (p[a] < lo(a, i) && i > 0) --i;
      if (p[a] > lo(a, i + 1) && i < n_[a] - 2) ++i;
      if (p[a] < lo(a, i) || p[a] > lo(a, i + 1)) return -1;
      ijk[a] = i;
    }
    const std::int64_t c = id(ijk);
    if (finite_cell(c)) return c;
    // p may lie on a face shared with a finite cell: take the first such cell in neighbour order.
    std::vector<std::int64_t> nb;
    neighbours(c, nb);
    for (const auto d : nb)
      if (contains(d, p)) return d;
    return -1;
  }

  void evaluate(std::int64_t cell, const Point3& p, double& value, Point3& gradient) const override {
    const auto ijk = index(cell);
    double x[3], f[8];
    for (int a = 0; a < 3; ++a) x[a] = (p[a] - lo(a, ijk[a])) / v_.spacing[a];
    for (int b = 0; b < 8; ++b)
      f[b] = static_cast<double>(data_[cell + (b & 1) + n_[0] * (((b >> 1) & 1) + n_[1] * ((b >> 2) & 1))]);
    // Interpolate along x, then y, then z, keeping the partial derivatives.
    const double f00 = f[0] + x[0] * (f[1] - f[0]), f10 = f[2] + x[0] * (f[3] - f[2]);
    const double f01 = f[4] + x[0] * (f[5] - f[4]), f11 = f[6] + x[0] * (f[7] - f[6]);
    const double d00 = f[1] - f[0], d10 = f[3] - f[2], d01 = f[5] - f[4], d11 = f[7] - f[6];
    const double g0 = f00 + x[1] * (f10 - f00), g1 = f01 + x[1] * (f11 - f01);
    value = g0 + x[2] * (g1 - g0);
    const double dx0 = d00 + x[1] * (d10 - d00), dx1 = d01 + x[1] * (d11 - d01);
    gradient[0] = (dx0 + x[2] * (dx1 - dx0)) / v_.spacing[0];
    const double dy0 = f10 - f00, dy1 = f11 - f01;
    gradient[1] = (dy0 + x[2] * (dy1 - dy0)) / v_.spacing[1];
    gradient[2] = (g1 - g0) / v_.spacing[2];
  }

  [[nodiscard]] bool contains(std::int64_t cell, const Point3& p) const override {
    const auto ijk = index(cell);
    for (int a = 0; a < 3; ++a)
      if (!(p[a] >= lo(a, ijk[a]) && p[a] <= lo(a, ijk[a] + 1))) return false;
    return true;
  }

  void neighbours(std::int64_t cell, std::vector<std::int64_t>& out) const override {
    out.clear();
    const auto c = index(cell);
    for (int dk = -1; dk <= 1; ++dk)
      for (int dj = -1; dj <= 1; ++dj)
        for (int di = -1; di <= 1; ++di) {
          if (di == 0 && dj == 0 && dk == 0) continue;
          const std::array<std::int64_t, 3> q{c[0] + di, c[1] + dj, c[2] + dk};
          bool inside = true;
          for (int a = 0; a < 3; ++a) inside = inside && q[a] >= 0 && q[a] <= n_[a] - 2;
          if (inside && finite_cell(id(q))) out.push_back(id(q));
        }
  }

  [[nodiscard]] double cell_size(std::int64_t /*cell*/) const override {
    return std::max({v_.spacing[0], v_.spacing[1], v_.spacing[2]});
  }

 private:
  /// World coordinate of grid plane i along axis a: the mesher's own formula with t = 0.
  [[nodiscard]] double lo(int a, std::int64_t i) const {
    return v_.origin[a] + static_cast<double>(i) * v_.spacing[a];
  }
  [[nodiscard]] std::int64_t id(const std::array<std::int64_t, 3>& q) const { return q[0] + n_[0] * (q[1] + n_[1] * q[2]); }
  [[nodiscard]] std::array<std::int64_t, 3> index(std::int64_t c) const {
    return {c % n_[0], (c / n_[0]) % n_[1], c / (n_[0] * n_[1])};
  }
  [[nodiscard]] bool finite_cell(std::int64_t c) const {
    if constexpr (std::is_floating_point_v<T>) {
      for (int b = 0; b < 8; ++b)
        if (!std::isfinite(data_[c + (b & 1) + n_[0] * (((b >> 1) & 1) + n_[1] * ((b >> 2) & 1))])) return false;
    }
    (void)c;
    return true;
  }

  VolumeView v_;  ///< (its values are data_)
  const T* data_;
  double iso_;
  std::array<std::int64_t, 3> n_{};
};

}  // namespace

std::unique_ptr<IsoField> grid_iso_field(const VolumeView& volume, double isovalue) {
  if (!std::isfinite(isovalue)) throw std::invalid_argument("grid_iso_field: the isovalue must be finite");
  if (volume.dims[0] < 0 || volume.dims[1] < 0 || volume.dims[2] < 0 ||
      std::visit([](const auto& a) { return a.size(); }, volume.values) != static_cast<std::size_t>(volume.num_points()))
    throw std::invalid_argument("grid_iso_field: the volume's value count does not match its dimensions");
  for (int a = 0; a < 3; ++a)
    if (!(volume.spacing[a] > 0) || !std::isfinite(volume.origin[a]))
      throw std::invalid_argument("grid_iso_field: spacing must be positive and the origin finite");
  return std::visit(
      [&](const auto& a) -> std::unique_ptr<IsoField> {
        using T = std::remove_const_t<typename std::decay_t<decltype(a)>::element_type>;
        return std::make_unique<GridIsoField<T>>(volume, a.data(), isovalue);
      },
      volume.values);
}

std::unique_ptr<IsoField> grid_iso_field(const Volume& volume, double isovalue) {
  return grid_iso_field(view(volume), isovalue);  // (the view's checks are the volume's)
}

}  // namespace snapmc::mesher
