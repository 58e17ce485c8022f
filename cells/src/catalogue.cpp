#include <snapmc/cells/catalogue.hpp>

#include <snapmc/hull/convex_hull.hpp>

#include <algorithm>
#include <array>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include <fmt/format.h>

namespace snapmc::cells {

namespace {

constexpr std::array<CellKind, 8> kAllKinds = {CellKind::Cube,      CellKind::Tetrahedron,     CellKind::Pyramid,
                                               CellKind::Bipyramid, CellKind::Wedge,           CellKind::Octahedron,
                                               CellKind::PentagonalPrism, CellKind::HexagonalPrism};
constexpr std::array<std::string_view, 8> kNames = {"cube",  "tetrahedron", "pyramid",          "bipyramid",
                                                    "wedge", "octahedron",  "pentagonal-prism", "hexagonal-prism"};

std::vector<IPoint> prism(const std::vector<std::array<std::int64_t, 2>>& base, std::int64_t height) {
  std::vector<IPoint> p;
  for (auto [x, y] : base) p.push_back({x, y, 0});
  for (auto [x, y] : base) p.push_back({x, y, height});
  return p;
}

std::vector<IPoint> reference_points(CellKind kind) {
  switch (kind) {
    case CellKind::Cube: {
      std::vector<IPoint> p;
      for (int i = 0; i < 8; ++i) p.push_back({2 * (i & 1), 2 * ((i >> 1) & 1), 2 * ((i >> 2) & 1)});
      return p;
    }
    case CellKind::Tetrahedron: return {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 2}};
    case CellKind::Pyramid: return {{0, 0, 0}, {4, 0, 0}, {4, 4, 0}, {0, 4, 0}, {2, 2, 4}};  // all even, as IJK
    case CellKind::Bipyramid: return {{0, 0, 0}, {6, 0, 0}, {0, 6, 0}, {2, 2, 4}, {2, 2, -4}};
    case CellKind::Wedge: return prism({{0, 0}, {2, 0}, {0, 2}}, 2);
    case CellKind::Octahedron: return {{2, 0, 0}, {0, 2, 0}, {-2, 0, 0}, {0, -2, 0}, {0, 0, 2}, {0, 0, -2}};
    case CellKind::PentagonalPrism: return prism({{0, 0}, {4, 0}, {6, 4}, {2, 6}, {-2, 4}}, 4);
    case CellKind::HexagonalPrism: return prism({{0, 0}, {4, 0}, {6, 4}, {4, 8}, {0, 8}, {-2, 4}}, 4);
  }
  throw std::logic_error("reference_points: unknown kind");
}

}  // namespace

std::span<const CellKind> all_cell_kinds() { return kAllKinds; }

std::string_view cell_kind_name(CellKind kind) { return kNames[static_cast<std::size_t>(kind)]; }

CellKind parse_cell_kind(std::string_view name) {
  for (std::size_t i = 0; i < kNames.size(); ++i)
    if (name == kNames[i]) return kAllKinds[i];
  if (name == "tet") return CellKind::Tetrahedron;
  if (name == "hex" || name == "hexahedron") return CellKind::Cube;
  if (name == "prism") return CellKind::Wedge;
  throw std::invalid_argument(fmt::format("unknown cell '{}' (expected one of: {}, or tet, hex, prism)", name,
                                          fmt::join(kNames, ", ")));
}

const Cell& reference_cell(CellKind kind) {
  static const std::array<Cell, 8> cells = [] {
    std::array<Cell, 8> c;
    for (std::size_t i = 0; i < kAllKinds.size(); ++i)
      c[i] = make_cell(std::string(kNames[i]), reference_points(kAllKinds[i]));
    return c;
  }();
  return cells[static_cast<std::size_t>(kind)];
}

Cell make_cell(std::string name, std::vector<IPoint> points) {
  if (points.size() < 4)
    throw std::invalid_argument(fmt::format("cell '{}': {} points given, a 3-D cell needs at least 4", name, points.size()));
  {
    std::set<IPoint> seen;
    for (std::size_t i = 0; i < points.size(); ++i)
      if (!seen.insert(points[i]).second)
        throw std::invalid_argument(fmt::format("cell '{}': point {} ({} {} {}) is a duplicate", name, i + 1,
                                                points[i][0], points[i][1], points[i][2]));
  }
  const hull::Hull h = hull::convex_hull(points);
  if (h.dimension < 3)
    throw std::invalid_argument(fmt::format("cell '{}': all points are {} (a cell must be 3-dimensional)", name,
                                            h.dimension == 2 ? "coplanar" : "collinear"));
  if (h.vertices.size() != points.size()) {
    std::vector<char> is_vertex(points.size(), 0);
    for (int v : h.vertices) is_vertex[static_cast<std::size_t>(v)] = 1;
    for (std::size_t i = 0; i < points.size(); ++i)
      if (!is_vertex[i])
        throw std::invalid_argument(fmt::format(
            "cell '{}': point {} ({} {} {}) is not a vertex of the convex hull (points must be in convex position)",
            name, i + 1, points[i][0], points[i][1], points[i][2]));
  }
  Cell c;
  c.name = std::move(name);
  c.vertices = std::move(points);
  c.facets = h.facets;
  std::set<Edge> edges;
  for (const auto& f : c.facets)
    for (std::size_t i = 0; i < f.size(); ++i) {
      const int a = f[i], b = f[(i + 1) % f.size()];
      edges.insert({std::min(a, b), std::max(a, b)});
    }
  c.edges.assign(edges.begin(), edges.end());
  return c;
}

namespace {

__extension__ typedef __int128 I128;

// An exact decimal: value = mantissa * 10^exponent.
struct Decimal {
  I128 mantissa = 0;
  int exponent = 0;
};

bool parse_decimal(const std::string& tok, Decimal& out) {
  std::size_t i = 0;
  bool neg = false;
  if (i < tok.size() && (tok[i] == '+' || tok[i] == '-')) neg = tok[i++] == '-';
  I128 m = 0;
  int exp = 0, digits = 0;
  bool any = false;
  for (; i < tok.size() && std::isdigit(static_cast<unsigned char>(tok[i])); ++i, any = true) {
    m = m * 10 + (tok[i] - '0');
    if (++digits > 30) return false;
  }
  if (i < tok.size() && tok[i] == '.') {
    for (++i; i < tok.size() && std::isdigit(static_cast<unsigned char>(tok[i])); ++i, any = true) {
      m = m * 10 + (tok[i] - '0');
      --exp;
      if (++digits > 30) return false;
    }
  }
  if (!any) return false;
  if (i < tok.size() && (tok[i] == 'e' || tok[i] == 'E')) {
    ++i;
    bool eneg = false;
    if (i < tok.size() && (tok[i] == '+' || tok[i] == '-')) eneg = tok[i++] == '-';
    int e = 0;
    bool edig = false;
    for (; i < tok.size() && std::isdigit(static_cast<unsigned char>(tok[i])); ++i, edig = true) {
      e = e * 10 + (tok[i] - '0');
      if (e > 60) return false;
    }
    if (!edig) return false;
    exp += eneg ? -e : e;
  }
  if (i != tok.size()) return false;
  out.mantissa = neg ? -m : m;
  out.exponent = exp;
  return true;
}

}  // namespace

Cell make_cell_from_decimals(std::string name, const std::vector<std::array<std::string, 3>>& coordinates) {
  std::vector<std::array<Decimal, 3>> rows;
  for (std::size_t i = 0; i < coordinates.size(); ++i) {
    std::array<Decimal, 3> row;
    for (std::size_t a = 0; a < 3; ++a)
      if (!parse_decimal(coordinates[i][a], row[a]))
        throw std::invalid_argument(fmt::format("point {}: '{}' is not a number", i + 1, coordinates[i][a]));
    rows.push_back(row);
  }
  // Scale every coordinate by one power of ten so all are integers, then double (exact).
  int min_exp = 0;
  for (const auto& r : rows)
    for (const auto& d : r) min_exp = std::min(min_exp, d.exponent);
  std::vector<IPoint> pts;
  constexpr I128 kLimit = I128{1} << 48;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    IPoint p{};
    for (int a = 0; a < 3; ++a) {
      const auto& d = rows[i][static_cast<std::size_t>(a)];
      I128 v = d.mantissa;
      for (int e = min_exp; e < d.exponent; ++e) {
        v *= 10;
        if (v > kLimit || v < -kLimit) break;
      }
      if (v > kLimit || v < -kLimit)
        throw std::invalid_argument(fmt::format(
            "point {}: coordinates need too many digits to be represented exactly (more than 2^48 after scaling "
            "by 10^{})", i + 1, -min_exp));
      p[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(2 * v);
    }
    pts.push_back(p);
  }
  return make_cell(std::move(name), std::move(pts));
}

Cell read_cell_file(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(fmt::format("{}: cannot open cell file", path.string()));
  std::vector<std::array<std::string, 3>> rows;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    std::vector<std::string> toks;
    for (std::string t; ls >> t;) toks.push_back(t);
    if (toks.empty()) continue;
    if (toks.size() != 3)
      throw std::runtime_error(
          fmt::format("{}:{}: expected 3 coordinates 'x y z', found {} fields", path.string(), lineno, toks.size()));
    Decimal d;
    for (const auto& t : toks)
      if (!parse_decimal(t, d))
        throw std::runtime_error(fmt::format("{}:{}: '{}' is not a number", path.string(), lineno, t));
    rows.push_back({toks[0], toks[1], toks[2]});
  }
  try {
    return make_cell_from_decimals(path.stem().string(), rows);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(fmt::format("{}: {}", path.string(), e.what()));
  }
}

}  // namespace snapmc::cells
