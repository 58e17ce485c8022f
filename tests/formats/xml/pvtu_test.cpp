// read_pvtu_index and read_pvtu_piece: ParaView-written partitioned meshes checked against their
// unpartitioned source, and small hand-written indexes and pieces for every rule and error.

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <stdexcept>

#include <snapmc/formats/unstructured_io.hpp>

#include "xml_test_util.hpp"

namespace fs = std::filesystem;
using namespace snapmc;
using namespace snapmc::formats;
using snapmc::test::expect_format_error;
using snapmc::test::scratch_dir;
using snapmc::test::write_file;

namespace {

const fs::path kPartitioned = fs::path(SNAPMC_TEST_DATA) / "partitioned";

bool has(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }

std::vector<std::string> field_names(const UnstructuredGrid& g) {
  std::vector<std::string> out;
  for (const auto& f : g.point_fields) out.push_back(f.name);
  return out;
}

std::vector<std::int64_t> cell_points(const UnstructuredGrid& g, std::size_t c) {
  return {g.connectivity.begin() + g.offsets[c], g.connectivity.begin() + g.offsets[c + 1]};
}

}  // namespace

// ------------------------------------------------------------------ ParaView-written pieces

// tests/data/partitioned (make_pieces.py): ParaView 5.11's RedistributeDataSet, GenerateGlobalIds,
// GhostCellsGenerator and XMLPUnstructuredGridWriter applied to <name>.vtu.
struct Partitioned {
  const char* name;
  std::size_t pieces;
  std::vector<std::string> fields;
  std::size_t cells, points;
};

void PrintTo(const Partitioned& p, std::ostream* os) { *os << p.name; }

class ParaViewPieces : public ::testing::TestWithParam<Partitioned> {};

TEST_P(ParaViewPieces, IndexIdsGhostsAndTheUnpartitionedMesh) {
  const Partitioned& d = GetParam();
  const PvtuIndex index = read_pvtu_index(kPartitioned / (std::string(d.name) + ".pvtu"));
  ASSERT_EQ(index.pieces.size(), d.pieces);
  EXPECT_EQ(index.ghost_level, 1);
  EXPECT_EQ(index.point_ids, "GlobalPointIds");
  EXPECT_EQ(index.cell_ids, "GlobalCellIds");
  for (std::size_t i = 0; i < d.pieces; ++i)
    EXPECT_EQ(index.pieces[i], kPartitioned / d.name / (std::string(d.name) + "_" + std::to_string(i) + ".vtu"));

  const UnstructuredGrid whole = read_vtu(kPartitioned / (std::string(d.name) + ".vtu"));
  ASSERT_EQ(whole.num_cells(), d.cells);
  ASSERT_EQ(whole.num_points(), d.points);
  ASSERT_EQ(field_names(whole), d.fields);
  // The unpartitioned mesh's points are distinct: coordinates identify a point.
  std::map<std::array<double, 3>, std::int64_t> whole_at;
  for (std::size_t v = 0; v < whole.num_points(); ++v) whole_at.emplace(whole.points[v], static_cast<std::int64_t>(v));
  ASSERT_EQ(whole_at.size(), whole.num_points());

  std::vector<GridPiece> pieces;
  for (std::size_t i = 0; i < d.pieces; ++i) pieces.push_back(read_pvtu_piece(index, i));

  std::map<std::int64_t, std::int64_t> whole_of_gid;  // global point id -> point of the unpartitioned mesh
  std::size_t own_cells = 0;
  std::set<std::int64_t> own_cell_ids;
  std::multiset<std::pair<int, std::vector<std::int64_t>>> own_cells_whole;   // type, corners in `whole`
  std::map<std::vector<std::int64_t>, std::pair<std::size_t, std::int64_t>> owner;  // sorted gids -> piece, cell id
  for (std::size_t i = 0; i < d.pieces; ++i) {
    SCOPED_TRACE("piece " + std::to_string(i));
    const GridPiece& p = pieces[i];
    const UnstructuredGrid& g = p.grid;
    EXPECT_EQ(p.source, index.pieces[i].string());
    ASSERT_GT(g.num_cells(), 0u);
    ASSERT_EQ(p.point_ids.size(), g.num_points());
    ASSERT_EQ(p.cell_ids.size(), g.num_cells());
    ASSERT_EQ(p.cell_ghost.size(), g.num_cells());
    for (const std::int64_t id : p.point_ids) ASSERT_TRUE(id >= 0 && id < static_cast<std::int64_t>(d.points)) << id;
    for (const std::int64_t id : p.cell_ids) ASSERT_GE(id, 0);
    // A global point id may occur twice in a piece: GhostCellsGenerator copies a point once for
    // each neighbour whose ghost cells use it. The points of own cells are there once.
    std::vector<bool> own_point(g.num_points(), false);
    for (std::size_t c = 0; c < g.num_cells(); ++c)
      if (!p.is_ghost(c))
        for (const std::int64_t v : cell_points(g, c)) own_point[static_cast<std::size_t>(v)] = true;
    std::map<std::int64_t, std::size_t> copies;
    for (std::size_t v = 0; v < g.num_points(); ++v) ++copies[p.point_ids[v]];
    for (std::size_t v = 0; v < g.num_points(); ++v)
      if (copies[p.point_ids[v]] > 1) {
        EXPECT_FALSE(own_point[v]) << "point " << v << " of an own cell has the repeated global id " << p.point_ids[v];
      }
    // The id and ghost arrays are taken out of the fields; the other cell array stays listed.
    EXPECT_EQ(field_names(g), d.fields);
    EXPECT_TRUE(has(g.other_arrays, "vtkOriginalCellIds"));
    EXPECT_FALSE(has(g.other_arrays, "GlobalCellIds"));
    EXPECT_FALSE(has(g.other_arrays, "vtkGhostType"));
    // Every global id is one point of the unpartitioned mesh, with its coordinates and value.
    for (std::size_t v = 0; v < g.num_points(); ++v) {
      const auto at = whole_at.find(g.points[v]);
      ASSERT_NE(at, whole_at.end()) << "point " << v << " is no point of " << d.name << ".vtu";
      const auto [it, fresh] = whole_of_gid.emplace(p.point_ids[v], at->second);
      ASSERT_EQ(it->second, at->second) << "global point id " << p.point_ids[v] << " names two points";
      for (std::size_t f = 0; f < d.fields.size(); ++f)
        EXPECT_EQ(g.point_fields[f].values[v], whole.point_fields[f].values[static_cast<std::size_t>(at->second)]);
    }
    std::size_t ghosts = 0;
    std::set<std::int64_t> ghost_ids;
    for (std::size_t c = 0; c < g.num_cells(); ++c) {
      EXPECT_TRUE(p.cell_ghost[c] == 0 || p.cell_ghost[c] == kGhostDuplicateCell) << int(p.cell_ghost[c]);
      if (p.is_ghost(c)) {
        ++ghosts;
        EXPECT_TRUE(ghost_ids.insert(p.cell_ids[c]).second) << "ghost cell id " << p.cell_ids[c] << " twice";
        continue;
      }
      ++own_cells;
      EXPECT_TRUE(own_cell_ids.insert(p.cell_ids[c]).second) << "cell id " << p.cell_ids[c] << " owned twice";
      std::vector<std::int64_t> corners = cell_points(g, c), gids;
      for (std::int64_t& v : corners) {
        gids.push_back(p.point_ids[static_cast<std::size_t>(v)]);
        v = whole_at.at(g.points[static_cast<std::size_t>(v)]);
      }
      own_cells_whole.emplace(g.cell_types[c], corners);
      std::sort(gids.begin(), gids.end());
      EXPECT_TRUE(owner.emplace(gids, std::pair{i, p.cell_ids[c]}).second);
    }
    EXPECT_GT(ghosts, 0u) << "ghost level 1: every piece has neighbours' cells";
  }
  EXPECT_EQ(whole_of_gid.size(), d.points) << "the global point ids cover every point once";

  // The own cells are the unpartitioned mesh's cells, each once, corners in the same order.
  EXPECT_EQ(own_cells, whole.num_cells());
  std::multiset<std::pair<int, std::vector<std::int64_t>>> whole_cells;
  for (std::size_t c = 0; c < whole.num_cells(); ++c) whole_cells.emplace(whole.cell_types[c], cell_points(whole, c));
  EXPECT_TRUE(own_cells_whole == whole_cells);

  // A ghost cell is an own cell of another piece: same corners (by global id), same cell id.
  for (std::size_t i = 0; i < d.pieces; ++i) {
    const GridPiece& p = pieces[i];
    for (std::size_t c = 0; c < p.grid.num_cells(); ++c) {
      if (!p.is_ghost(c)) continue;
      std::vector<std::int64_t> gids;
      for (const std::int64_t v : cell_points(p.grid, c)) gids.push_back(p.point_ids[static_cast<std::size_t>(v)]);
      std::sort(gids.begin(), gids.end());
      const auto o = owner.find(gids);
      ASSERT_NE(o, owner.end()) << "piece " << i << " ghost cell " << c << " is nobody's own cell";
      EXPECT_NE(o->second.first, i) << "piece " << i << " ghost cell " << c << " is its own";
      EXPECT_EQ(o->second.second, p.cell_ids[c]);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Committed, ParaViewPieces,
                         ::testing::Values(Partitioned{"tets", 3, {"gyroid", "steps"}, 2560, 729},
                                           Partitioned{"mixed", 4, {"tangle"}, 747, 368}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(ParaViewPieceFiles, MixedHasEveryCellKind) {
  const PvtuIndex index = read_pvtu_index(kPartitioned / "mixed.pvtu");
  std::map<int, std::size_t> own;
  for (std::size_t i = 0; i < index.pieces.size(); ++i) {
    const GridPiece p = read_pvtu_piece(index, i);
    for (std::size_t c = 0; c < p.grid.num_cells(); ++c)
      if (!p.is_ghost(c)) ++own[p.grid.cell_types[c]];
  }
  EXPECT_EQ(own, (std::map<int, std::size_t>{{10, 597}, {12, 125}, {14, 25}}));
}

// read_vtu is unchanged: a piece file read on its own keeps the id and ghost arrays as fields.
TEST(ParaViewPieceFiles, ReadVtuOfAPieceKeepsEveryArray) {
  const fs::path file = kPartitioned / "tets" / "tets_0.vtu";
  const UnstructuredGrid g = read_vtu(file);
  EXPECT_EQ(field_names(g), (std::vector<std::string>{"gyroid", "steps", "GlobalPointIds", "vtkGhostType"}));
  EXPECT_EQ(g.other_arrays, (std::vector<std::string>{"vtkOriginalCellIds", "GlobalCellIds", "vtkGhostType"}));
  const GridPiece p = read_pvtu_piece(read_pvtu_index(kPartitioned / "tets.pvtu"), 0);
  EXPECT_EQ(p.grid.points, g.points);
  EXPECT_EQ(p.grid.cell_types, g.cell_types);
  EXPECT_EQ(p.grid.offsets, g.offsets);
  EXPECT_EQ(p.grid.connectivity, g.connectivity);
  EXPECT_EQ(p.grid.point_fields[0].values, g.point_fields[0].values);
  EXPECT_EQ(p.grid.point_fields[1].values, g.point_fields[1].values);
  ASSERT_EQ(g.point_fields[2].values.size(), p.point_ids.size());
  for (std::size_t v = 0; v < p.point_ids.size(); ++v)
    EXPECT_EQ(static_cast<double>(p.point_ids[v]), g.point_fields[2].values[v]);
}

// ------------------------------------------------------------------ hand-written files

namespace {

// A .vtu piece of two tetrahedra on five points, ASCII; the data sections as given.
struct PieceText {
  std::string np = "5", nc = "2";
  std::string pd_attrs;  // attributes of <PointData>, e.g. " GlobalIds=\"ids\""
  std::string pd = "<DataArray type=\"Float64\" Name=\"s\" format=\"ascii\">1 2 3 4 5</DataArray>"
                   "<DataArray type=\"Int64\" Name=\"GlobalPointIds\" format=\"ascii\">10 11 12 13 14</DataArray>";
  std::string cd_attrs, cd;
  bool point_data = true;
  std::string points = "0 0 0  1 0 0  0 1 0  0 0 1  1 1 1", conn = "0 1 2 3  1 2 3 4", offs = "4 8", types = "10 10";
};

std::string piece_xml(const PieceText& p) {
  return "<Piece NumberOfPoints=\"" + p.np + "\" NumberOfCells=\"" + p.nc + "\">\n" +
         (p.point_data ? "<PointData" + p.pd_attrs + ">" + p.pd + "</PointData>\n" : "") + "<CellData" + p.cd_attrs +
         ">" + p.cd + "</CellData>\n<Points><DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">" +
         p.points + "</DataArray></Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">" +
         p.conn + "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">" + p.offs +
         "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">" + p.types +
         "</DataArray>\n</Cells>\n</Piece>\n";
}

std::string vtu_xml(std::initializer_list<PieceText> pieces) {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\">\n<UnstructuredGrid>\n";
  for (const auto& p : pieces) s += piece_xml(p);
  return s + "</UnstructuredGrid>\n</VTKFile>\n";
}

struct IndexText {
  std::vector<std::string> sources;
  std::string grid_attrs = " GhostLevel=\"1\"";
  std::string ppd_attrs, pcd_attrs;
  std::string piece_extra;  // appended as one more <Piece ...> line, verbatim
};

std::string pvtu_xml(const IndexText& x) {
  std::string s = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"1.0\">\n<PUnstructuredGrid" +
                  x.grid_attrs + ">\n<PPointData" + x.ppd_attrs + "><PDataArray type=\"Float64\" Name=\"s\"/></PPointData>\n" +
                  "<PCellData" + x.pcd_attrs + "/>\n<PPoints><PDataArray type=\"Float64\" NumberOfComponents=\"3\"/></PPoints>\n";
  for (const auto& src : x.sources) s += "<Piece Source=\"" + src + "\"/>\n";
  return s + x.piece_extra + "</PUnstructuredGrid>\n</VTKFile>\n";
}

// Writes `piece` as dir/name and an index dir/name.pvtu of that one piece; returns its piece 0.
GridPiece read_one(const fs::path& dir, const std::string& name, const std::string& piece, IndexText x = {}) {
  write_file(dir / name, piece);
  x.sources = {name};
  write_file(dir / (name + ".pvtu"), pvtu_xml(x));
  return read_pvtu_piece(read_pvtu_index(dir / (name + ".pvtu")), 0);
}

void expect_piece_error(const fs::path& dir, const std::string& name, const std::string& piece,
                        std::initializer_list<std::string> parts, IndexText x = {}) {
  SCOPED_TRACE(name);
  write_file(dir / name, piece);
  x.sources = {name};
  write_file(dir / (name + ".pvtu"), pvtu_xml(x));
  const PvtuIndex index = read_pvtu_index(dir / (name + ".pvtu"));
  expect_format_error([&] { (void)read_pvtu_piece(index, 0); }, parts);
  expect_format_error([&] { (void)read_pvtu_piece(index, 0); }, {(dir / name).string()});
}

std::string ids_array(const std::string& name, const std::string& type, const std::string& values,
                      const std::string& attrs = "") {
  return "<DataArray type=\"" + type + "\" Name=\"" + name + "\"" + attrs + " format=\"ascii\">" + values +
         "</DataArray>";
}

const std::string kScalar = "<DataArray type=\"Float64\" Name=\"s\" format=\"ascii\">1 2 3 4 5</DataArray>";

}  // namespace

TEST(PvtuIndexFile, RelativeAndAbsoluteSourcesGhostLevelAndGlobalIds) {
  const auto dir = scratch_dir();
  fs::create_directories(dir / "sub");
  fs::create_directories(dir / "elsewhere");
  PieceText a, b;
  a.cd = ids_array("GlobalCellIds", "Int64", "0 1");
  b.pd = kScalar + ids_array("GlobalPointIds", "Int64", "20 21 22 23 24");
  b.cd = ids_array("GlobalCellIds", "Int64", "2 3");
  write_file(dir / "sub" / "a.vtu", vtu_xml({a}));
  write_file(dir / "elsewhere" / "b.vtu", vtu_xml({b}));
  IndexText x;
  x.sources = {"sub/a.vtu", (dir / "elsewhere" / "b.vtu").string(), "../" + dir.filename().string() + "/sub/a.vtu"};
  x.ppd_attrs = " GlobalIds=\"GlobalPointIds\"";
  x.pcd_attrs = " GlobalIds=\"GlobalCellIds\"";
  x.grid_attrs = " GhostLevel=\"2\"";
  write_file(dir / "i.pvtu", pvtu_xml(x));
  const PvtuIndex index = read_pvtu_index(dir / "i.pvtu");
  EXPECT_EQ(index.file, dir / "i.pvtu");
  ASSERT_EQ(index.pieces.size(), 3u);
  EXPECT_EQ(index.pieces[0], dir / "sub/a.vtu");
  EXPECT_EQ(index.pieces[1], dir / "elsewhere" / "b.vtu");
  EXPECT_EQ(index.pieces[2], dir / ("../" + dir.filename().string() + "/sub/a.vtu"));
  EXPECT_EQ(index.ghost_level, 2);
  EXPECT_EQ(index.point_ids, "GlobalPointIds");
  EXPECT_EQ(index.cell_ids, "GlobalCellIds");
  EXPECT_EQ(read_pvtu_piece(index, 0).point_ids, (std::vector<std::int64_t>{10, 11, 12, 13, 14}));
  const GridPiece pb = read_pvtu_piece(index, 1);
  EXPECT_EQ(pb.point_ids, (std::vector<std::int64_t>{20, 21, 22, 23, 24}));
  EXPECT_EQ(pb.cell_ids, (std::vector<std::int64_t>{2, 3}));
  EXPECT_EQ(pb.source, (dir / "elsewhere" / "b.vtu").string());
  EXPECT_EQ(read_pvtu_piece(index, 2).point_ids, (std::vector<std::int64_t>{10, 11, 12, 13, 14}));
  EXPECT_THROW((void)read_pvtu_piece(index, 3), std::out_of_range);

  // Without the attributes: GhostLevel 0, no id names. An index in the working folder.
  x.grid_attrs = x.ppd_attrs = x.pcd_attrs = "";
  write_file(dir / "sub" / "bare.pvtu", pvtu_xml(x));
  const PvtuIndex bare = read_pvtu_index(dir / "sub" / "bare.pvtu");
  EXPECT_EQ(bare.ghost_level, 0);
  EXPECT_TRUE(bare.point_ids.empty());
  EXPECT_TRUE(bare.cell_ids.empty());
  EXPECT_EQ(bare.pieces[0], dir / "sub" / "sub/a.vtu");
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  const PvtuIndex here = read_pvtu_index("i.pvtu");
  fs::current_path(cwd);
  EXPECT_EQ(here.pieces[0], fs::path("sub/a.vtu"));
}

TEST(PvtuIndexFile, BadIndexNamesFile) {
  const auto dir = scratch_dir();
  IndexText x;
  x.sources = {"a.vtu"};
  x.piece_extra = "<Piece/>\n";
  write_file(dir / "nosource.pvtu", pvtu_xml(x));
  expect_format_error([&] { (void)read_pvtu_index(dir / "nosource.pvtu"); }, {"nosource.pvtu", "Piece 1", "Source"});
  x.piece_extra = "<Piece Source=\"\"/>\n";
  write_file(dir / "emptysource.pvtu", pvtu_xml(x));
  expect_format_error([&] { (void)read_pvtu_index(dir / "emptysource.pvtu"); }, {"emptysource.pvtu", "Piece 1", "Source"});
  x.piece_extra.clear();
  x.sources.clear();
  write_file(dir / "nopiece.pvtu", pvtu_xml(x));
  expect_format_error([&] { (void)read_pvtu_index(dir / "nopiece.pvtu"); }, {"nopiece.pvtu", "no <Piece>"});
  x.sources = {"a.vtu"};
  x.grid_attrs = " GhostLevel=\"-1\"";
  write_file(dir / "ghost.pvtu", pvtu_xml(x));
  expect_format_error([&] { (void)read_pvtu_index(dir / "ghost.pvtu"); }, {"ghost.pvtu", "GhostLevel=-1"});
  x.grid_attrs = " GhostLevel=\"one\"";
  write_file(dir / "ghost2.pvtu", pvtu_xml(x));
  expect_format_error([&] { (void)read_pvtu_index(dir / "ghost2.pvtu"); }, {"ghost2.pvtu", "GhostLevel", "one"});
  write_file(dir / "a.vtu", vtu_xml({PieceText{}}));
  expect_format_error([&] { (void)read_pvtu_index(dir / "a.vtu"); }, {"a.vtu", "PUnstructuredGrid"});
  expect_format_error([&] { (void)read_pvtu_index(dir / "absent.pvtu"); }, {"absent.pvtu", "cannot open"});
}

TEST(PvtuPiece, MissingPieceFileNamesIndexAndPiece) {
  const auto dir = scratch_dir();
  write_file(dir / "a.vtu", vtu_xml({PieceText{}}));
  IndexText x;
  x.sources = {"a.vtu", "parts/gone.vtu"};
  write_file(dir / "i.pvtu", pvtu_xml(x));
  const PvtuIndex index = read_pvtu_index(dir / "i.pvtu");  // the index alone opens no piece
  EXPECT_EQ(read_pvtu_piece(index, 0).point_ids.size(), 5u);
  expect_format_error([&] { (void)read_pvtu_piece(index, 1); },
                      {(dir / "i.pvtu").string(), "Piece 1", (dir / "parts/gone.vtu").string(), "missing"});
}

TEST(PvtuPiece, IdsGhostsAndFieldsOfAHandWrittenPiece) {
  const auto dir = scratch_dir();
  PieceText t;
  t.pd_attrs = " Scalars=\"s\" GlobalIds=\"GlobalPointIds\"";
  t.pd += ids_array("vtkGhostType", "UInt8", "0 0 0 1 1") + ids_array("v", "Float32", "1 0 0  2 0 0  3 0 0  4 0 0  5 0 0",
                                                                       " NumberOfComponents=\"3\"");
  t.cd_attrs = " GlobalIds=\"GlobalCellIds\"";
  t.cd = ids_array("GlobalCellIds", "Int32", "7 3") + ids_array("vtkGhostType", "UInt8", "2 1") +
         ids_array("material", "Int32", "5 6");
  const GridPiece p = read_one(dir, "p.vtu", vtu_xml({t}));
  EXPECT_EQ(p.point_ids, (std::vector<std::int64_t>{10, 11, 12, 13, 14}));
  EXPECT_EQ(p.cell_ids, (std::vector<std::int64_t>{7, 3}));
  EXPECT_EQ(p.cell_ghost, (std::vector<std::uint8_t>{2, 1}));
  EXPECT_FALSE(p.is_ghost(0));  // another vtkGhostType bit (HIGHCONNECTIVITYCELL), not a duplicate
  EXPECT_TRUE(p.is_ghost(1));
  EXPECT_EQ(field_names(p.grid), (std::vector<std::string>{"s", "v"}));
  EXPECT_EQ(p.grid.point_fields[0].values, (std::vector<double>{1, 2, 3, 4, 5}));
  EXPECT_EQ(p.grid.other_arrays, std::vector<std::string>{"material"});
  EXPECT_EQ(p.grid.num_cells(), 2u);
  EXPECT_EQ(p.source, (dir / "p.vtu").string());

  // read_vtu of the same file: every array still a field (or listed), as before.
  const UnstructuredGrid g = read_vtu(dir / "p.vtu");
  EXPECT_EQ(field_names(g), (std::vector<std::string>{"s", "GlobalPointIds", "vtkGhostType", "v"}));
  EXPECT_EQ(g.point_fields[1].values, (std::vector<double>{10, 11, 12, 13, 14}));
  EXPECT_EQ(g.other_arrays, (std::vector<std::string>{"GlobalCellIds", "vtkGhostType", "material"}));
  EXPECT_EQ(g.connectivity, p.grid.connectivity);

  // No cell ids, no ghost flags: both empty, every cell its own.
  PieceText plain;
  const GridPiece q = read_one(dir, "plain.vtu", vtu_xml({plain}));
  EXPECT_TRUE(q.cell_ids.empty());
  EXPECT_TRUE(q.cell_ghost.empty());
  EXPECT_FALSE(q.is_ghost(0));
  EXPECT_EQ(field_names(q.grid), std::vector<std::string>{"s"});
}

TEST(PvtuPiece, IdsThroughTheIndexGlobalIds) {
  const auto dir = scratch_dir();
  PieceText t;
  t.pd = kScalar + ids_array("nodes", "Int32", "4 3 2 1 0");
  t.cd = ids_array("elems", "UInt16", "9 8");
  IndexText x;
  x.ppd_attrs = " GlobalIds=\"nodes\"";
  x.pcd_attrs = " GlobalIds=\"elems\"";
  const GridPiece p = read_one(dir, "p.vtu", vtu_xml({t}), x);
  EXPECT_EQ(p.point_ids, (std::vector<std::int64_t>{4, 3, 2, 1, 0}));
  EXPECT_EQ(p.cell_ids, (std::vector<std::int64_t>{9, 8}));
  EXPECT_EQ(field_names(p.grid), std::vector<std::string>{"s"});
  EXPECT_TRUE(p.grid.other_arrays.empty());
  // Without the index's names, "nodes" is no id array name.
  expect_piece_error(dir, "noindex.vtu", vtu_xml({t}), {"Piece 0 PointData", "no global point ids", "'nodes'"});
  // The piece's own attribute wins over the index's; the array the index names stays a field.
  t.pd += ids_array("GlobalPointIds", "Int64", "10 11 12 13 14");
  t.pd_attrs = " GlobalIds=\"GlobalPointIds\"";
  const GridPiece own = read_one(dir, "own.vtu", vtu_xml({t}), x);
  EXPECT_EQ(own.point_ids, (std::vector<std::int64_t>{10, 11, 12, 13, 14}));
  EXPECT_EQ(field_names(own.grid), (std::vector<std::string>{"s", "nodes"}));
  // An index naming an array the piece lacks.
  t.pd = kScalar + ids_array("GlobalPointIds", "Int64", "10 11 12 13 14");
  t.pd_attrs.clear();
  expect_piece_error(dir, "lacks.vtu", vtu_xml({t}), {"Piece 0 PointData", "'nodes'", "lacks.vtu.pvtu", "PPointData"}, x);
  x.ppd_attrs.clear();
  t.cd.clear();
  expect_piece_error(dir, "lackscells.vtu", vtu_xml({t}), {"Piece 0 CellData", "'elems'", "PCellData"}, x);
  // A piece's own attribute naming nothing.
  t.pd_attrs = " GlobalIds=\"nope\"";
  expect_piece_error(dir, "nope.vtu", vtu_xml({t}), {"Piece 0 PointData", "GlobalIds=\"nope\"", "'GlobalPointIds'"});
  t.pd_attrs.clear();
  t.cd_attrs = " GlobalIds=\"nope\"";
  expect_piece_error(dir, "nopecells.vtu", vtu_xml({t}), {"Piece 0 CellData", "GlobalIds=\"nope\""});
}

TEST(PvtuPiece, FallbackNames) {
  const auto dir = scratch_dir();
  for (const char* name : {"GlobalPointIds", "GlobalNodeId", "GlobalNodeIds", "vtkGlobalIds"}) {
    SCOPED_TRACE(name);
    PieceText t;
    t.pd = kScalar + ids_array(name, "Int64", "5 6 7 8 9");
    const GridPiece p = read_one(dir, std::string(name) + ".vtu", vtu_xml({t}));
    EXPECT_EQ(p.point_ids, (std::vector<std::int64_t>{5, 6, 7, 8, 9}));
    EXPECT_EQ(field_names(p.grid), std::vector<std::string>{"s"});
  }
  for (const char* name : {"GlobalCellIds", "GlobalElementId", "GlobalElementIds"}) {
    SCOPED_TRACE(name);
    PieceText t;
    t.cd = ids_array(name, "Int64", "1 0");
    const GridPiece p = read_one(dir, std::string(name) + "_c.vtu", vtu_xml({t}));
    EXPECT_EQ(p.cell_ids, (std::vector<std::int64_t>{1, 0}));
    EXPECT_TRUE(p.grid.other_arrays.empty());
  }
  // The first name of the list wins, wherever the arrays stand; the other stays a field.
  PieceText t;
  t.pd = kScalar + ids_array("vtkGlobalIds", "Int64", "0 1 2 3 4") + ids_array("GlobalNodeId", "Int64", "5 6 7 8 9");
  const GridPiece p = read_one(dir, "two.vtu", vtu_xml({t}));
  EXPECT_EQ(p.point_ids, (std::vector<std::int64_t>{5, 6, 7, 8, 9}));
  EXPECT_EQ(field_names(p.grid), (std::vector<std::string>{"s", "vtkGlobalIds"}));
}

TEST(PvtuPiece, EveryIntegerTypeReadExactly) {
  const auto dir = scratch_dir();
  for (const char* type : {"Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64", "Int", "IdType"}) {
    SCOPED_TRACE(type);
    PieceText t;
    t.pd = kScalar + ids_array("GlobalPointIds", type, "0 1 2 3 127");
    t.cd = ids_array("GlobalCellIds", type, "126 1");
    const GridPiece p = read_one(dir, std::string(type) + ".vtu", vtu_xml({t}));
    EXPECT_EQ(p.point_ids, (std::vector<std::int64_t>{0, 1, 2, 3, 127}));
    EXPECT_EQ(p.cell_ids, (std::vector<std::int64_t>{126, 1}));
  }
  // Beyond double's 53 bits: no rounding.
  PieceText t;
  t.pd = kScalar + ids_array("GlobalPointIds", "Int64", "9007199254740993 9007199254740992 1 2 9223372036854775807");
  t.cd = ids_array("GlobalCellIds", "UInt64", "9223372036854775807 9007199254740995");
  const GridPiece p = read_one(dir, "big.vtu", vtu_xml({t}));
  EXPECT_EQ(p.point_ids,
            (std::vector<std::int64_t>{9007199254740993, 9007199254740992, 1, 2, 9223372036854775807}));
  EXPECT_EQ(p.cell_ids, (std::vector<std::int64_t>{9223372036854775807, 9007199254740995}));
  t.cd = ids_array("GlobalCellIds", "UInt64", "9223372036854775808 0");
  expect_piece_error(dir, "toobig.vtu", vtu_xml({t}), {"'GlobalCellIds'", "out of range"});
}

TEST(PvtuPiece, BadIdsNameFileAndArray) {
  const auto dir = scratch_dir();
  PieceText t;
  t.pd = kScalar;
  expect_piece_error(dir, "noids.vtu", vtu_xml({t}),
                     {"Piece 0 PointData", "no global point ids", "GlobalIds attribute", "GlobalPointIds",
                      "Generate Global Ids", "'s'"});
  t.point_data = false;
  expect_piece_error(dir, "nopd.vtu", vtu_xml({t}), {"Piece 0 PointData", "no global point ids", "none"});
  t = {};
  for (const char* type : {"Float32", "Float64"}) {
    t.pd = kScalar + ids_array("GlobalPointIds", type, "0 1 2 3 4");
    expect_piece_error(dir, std::string(type) + ".vtu", vtu_xml({t}),
                       {"Piece 0 PointData DataArray 'GlobalPointIds'", "global point ids", "integer type"});
  }
  t.pd = kScalar + ids_array("GlobalPointIds", "Int64", "0 1 2 -2 -3");
  expect_piece_error(dir, "neg.vtu", vtu_xml({t}), {"'GlobalPointIds'", "entry 3", "-2", "negative"});
  t.pd = kScalar + ids_array("GlobalPointIds", "Int64", "0 1 2 3 4 5 6 7 8 9", " NumberOfComponents=\"2\"");
  expect_piece_error(dir, "comp.vtu", vtu_xml({t}), {"'GlobalPointIds'", "NumberOfComponents=2"});
  t.pd = kScalar + ids_array("GlobalPointIds", "Int64", "0 1 2");
  expect_piece_error(dir, "short.vtu", vtu_xml({t}), {"'GlobalPointIds'", "3 ids", "per point (5)"});
  t = {};
  t.cd = ids_array("GlobalCellIds", "Float32", "0 1");
  expect_piece_error(dir, "fcell.vtu", vtu_xml({t}), {"Piece 0 CellData DataArray 'GlobalCellIds'", "integer type"});
  t.cd = ids_array("GlobalCellIds", "Int8", "0 -1");
  expect_piece_error(dir, "negcell.vtu", vtu_xml({t}), {"'GlobalCellIds'", "entry 1", "-1"});
  t.cd = ids_array("GlobalCellIds", "Int8", "0 1 2");
  expect_piece_error(dir, "longcell.vtu", vtu_xml({t}), {"'GlobalCellIds'", "3 ids", "per cell (2)"});
}

TEST(PvtuPiece, BadGhostTypeNamesFileAndArray) {
  const auto dir = scratch_dir();
  PieceText t;
  t.cd = ids_array("vtkGhostType", "Int32", "0 1");
  expect_piece_error(dir, "type.vtu", vtu_xml({t}), {"Piece 0 CellData DataArray 'vtkGhostType'", "Int32", "UInt8"});
  t.cd = ids_array("vtkGhostType", "UInt8", "0 1 0");
  expect_piece_error(dir, "size.vtu", vtu_xml({t}), {"'vtkGhostType'", "3 values", "one per cell (2)"});
  t.cd = ids_array("vtkGhostType", "UInt8", "0 1 0 1", " NumberOfComponents=\"2\"");
  expect_piece_error(dir, "comp.vtu", vtu_xml({t}), {"'vtkGhostType'", "NumberOfComponents=2"});
  // A PointData vtkGhostType is dropped whatever it is (only the cell flags are read).
  t.cd.clear();
  t.pd += ids_array("vtkGhostType", "Float32", "0 0 1 1 0");
  const GridPiece p = read_one(dir, "pointghost.vtu", vtu_xml({t}));
  EXPECT_EQ(field_names(p.grid), std::vector<std::string>{"s"});
  EXPECT_TRUE(p.cell_ghost.empty());
}

TEST(PvtuPiece, SeveralPiecesInOneFileAreAppended) {
  const auto dir = scratch_dir();
  PieceText a, b, empty;
  a.cd = ids_array("GlobalCellIds", "Int64", "0 1") + ids_array("vtkGhostType", "UInt8", "0 1");
  b.pd = kScalar + ids_array("GlobalNodeIds", "Int32", "13 14 15 16 17");  // its own fallback name
  b.cd = ids_array("GlobalCellIds", "Int64", "1 2");
  empty.np = empty.nc = "0";
  empty.pd = "<DataArray type=\"Float64\" Name=\"s\" format=\"ascii\"></DataArray>";  // no ids: it has no points
  empty.cd = empty.points = empty.conn = empty.offs = empty.types = "";
  const GridPiece p = read_one(dir, "ab.vtu", vtu_xml({a, empty, b}));
  EXPECT_EQ(p.grid.num_points(), 10u);
  EXPECT_EQ(p.grid.num_cells(), 4u);
  EXPECT_EQ(p.point_ids, (std::vector<std::int64_t>{10, 11, 12, 13, 14, 13, 14, 15, 16, 17}));
  EXPECT_EQ(p.cell_ids, (std::vector<std::int64_t>{0, 1, 1, 2}));
  EXPECT_EQ(p.cell_ghost, (std::vector<std::uint8_t>{0, 1, 0, 0}));  // b has no flags: its cells are its own
  EXPECT_EQ(p.grid.connectivity, (std::vector<std::int64_t>{0, 1, 2, 3, 1, 2, 3, 4, 5, 6, 7, 8, 6, 7, 8, 9}));
  EXPECT_EQ(field_names(p.grid), std::vector<std::string>{"s"});
  EXPECT_EQ(p.grid.point_fields[0].values.size(), 10u);
  // Flags in a later piece only: the earlier piece's cells get 0.
  PieceText c;
  c.cd = ids_array("vtkGhostType", "UInt8", "1 1");
  EXPECT_EQ(read_one(dir, "ac.vtu", vtu_xml({PieceText{}, c})).cell_ghost, (std::vector<std::uint8_t>{0, 0, 1, 1}));
  // Cell ids in some pieces but not others.
  PieceText none;
  expect_piece_error(dir, "an.vtu", vtu_xml({a, none}), {"Piece 1 CellData", "no global cell ids"});
  expect_piece_error(dir, "na.vtu", vtu_xml({none, a}), {"Piece 1 CellData", "'GlobalCellIds'", "have none"});
  // Point ids missing in a later piece.
  PieceText noids;
  noids.pd = kScalar;
  expect_piece_error(dir, "ax.vtu", vtu_xml({a, noids}), {"Piece 1 PointData", "no global point ids"});
}

TEST(PvtuPiece, EmptyPieceNeedsNoIds) {
  const auto dir = scratch_dir();
  PieceText empty;
  empty.np = empty.nc = "0";
  empty.pd = empty.points = empty.conn = empty.offs = empty.types = "";
  IndexText x;
  x.ppd_attrs = " GlobalIds=\"GlobalPointIds\"";
  x.pcd_attrs = " GlobalIds=\"GlobalCellIds\"";
  const GridPiece p = read_one(dir, "empty.vtu", vtu_xml({empty}), x);
  EXPECT_EQ(p.grid.num_points(), 0u);
  EXPECT_TRUE(p.point_ids.empty());
  EXPECT_TRUE(p.cell_ids.empty());
  EXPECT_TRUE(p.cell_ghost.empty());
}

// Prefixes and single-byte corruptions of a ParaView piece: read_pvtu_piece either succeeds or
// throws FormatError, never anything else (and never crashes).
TEST(PvtuRobustness, TruncatedAndCorruptedPiecesThrowOnlyFormatError) {
  const auto dir = scratch_dir();
  const std::string text = snapmc::test::read_file(kPartitioned / "mixed" / "mixed_1.vtu");
  ASSERT_FALSE(text.empty());
  IndexText x;
  x.sources = {"p.vtu"};
  x.ppd_attrs = " GlobalIds=\"GlobalPointIds\"";
  x.pcd_attrs = " GlobalIds=\"GlobalCellIds\"";
  write_file(dir / "i.pvtu", pvtu_xml(x));
  const PvtuIndex index = read_pvtu_index(dir / "i.pvtu");
  int failures = 0;
  auto run = [&](const std::string& content, const std::string& what) {
    write_file(dir / "p.vtu", content);
    try {
      (void)read_pvtu_piece(index, 0);
    } catch (const FormatError&) {
    } catch (const std::exception& e) {
      if (++failures < 10) ADD_FAILURE() << what << ": non-FormatError exception: " << e.what();
    }
  };
  run(text, "whole");
  for (std::size_t cut = 0; cut < text.size(); cut += 11) run(text.substr(0, cut), "cut at " + std::to_string(cut));
  for (std::size_t at = 0; at < text.size(); at += 7) {
    std::string t = text;
    t[at] = static_cast<char>(t[at] ^ 0x21);
    run(t, "byte " + std::to_string(at) + " changed");
  }
  EXPECT_EQ(failures, 0);
}
