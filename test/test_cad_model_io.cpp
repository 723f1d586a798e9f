#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

namespace {

using pcl::cad_tracking::CadModelPart;
using pcl::cad_tracking::InputError;
using pcl::cad_tracking::loadCadModel;
using pcl::cad_tracking::loadCaoModel;
using pcl::cad_tracking::parseCadModelPart;
using pcl::cad_tracking::TriangleMesh;

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;

std::string
fixture(const std::string& name)
{
  return std::string(PCL_CAD_TRACKING_TEST_DATA_DIR) + "/models/" + name;
}

std::string
vispFile(const std::string& relative)
{
  return std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) + "/" + relative;
}

/** A fresh directory for generated files, removed with everything in it at the end of the test. */
class TemporaryDirectory
{
public:
  TemporaryDirectory()
  {
    std::random_device random;
    path_ = fs::temp_directory_path() /
            ("test_cad_model_io_" + std::to_string(random()) + "_" +
             std::to_string(static_cast<unsigned long>(::testing::UnitTest::GetInstance()->random_seed())));
    fs::create_directories(path_);
  }
  ~TemporaryDirectory()
  {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  TemporaryDirectory(const TemporaryDirectory&) = delete;
  TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;

  /** Writes `content` byte for byte into `name` and returns its path. */
  std::string write(const std::string& name, const std::string& content) const
  {
    const fs::path file = path_ / name;
    fs::create_directories(file.parent_path());
    std::ofstream stream(file, std::ios::binary);
    stream << content;
    return file.string();
  }

  std::string path(const std::string& name) const
  {
    return (path_ / name).string();
  }

private:
  fs::path path_;
};

double
surfaceArea_m2(const TriangleMesh& mesh)
{
  double area_m2 = 0.0;
  for (const Eigen::Vector3i& triangle : mesh.triangles) {
    const Eigen::Vector3d a = mesh.vertices_model_m[triangle[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices_model_m[triangle[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices_model_m[triangle[2]].cast<double>();
    area_m2 += 0.5 * (b - a).cross(c - a).norm();
  }
  return area_m2;
}

/** Volume by the divergence theorem: positive exactly when a closed mesh is wound counter-clockwise from outside. */
double
signedVolume_m3(const TriangleMesh& mesh)
{
  double volume_m3 = 0.0;
  for (const Eigen::Vector3i& triangle : mesh.triangles)
    volume_m3 +=
        mesh.vertices_model_m[triangle[0]].cast<double>().dot(mesh.vertices_model_m[triangle[1]].cast<double>().cross(
            mesh.vertices_model_m[triangle[2]].cast<double>())) /
        6.0;
  return volume_m3;
}

Eigen::Vector3d
triangleNormal(const TriangleMesh& mesh, std::size_t index)
{
  const Eigen::Vector3i& triangle = mesh.triangles[index];
  const Eigen::Vector3d a = mesh.vertices_model_m[triangle[0]].cast<double>();
  const Eigen::Vector3d b = mesh.vertices_model_m[triangle[1]].cast<double>();
  const Eigen::Vector3d c = mesh.vertices_model_m[triangle[2]].cast<double>();
  return (b - a).cross(c - a).normalized();
}

void
expectBounds(const TriangleMesh& mesh, const Eigen::Vector3d& expected_min_m, const Eigen::Vector3d& expected_max_m,
             double tolerance_m)
{
  Eigen::Vector3f min_m, max_m;
  ASSERT_TRUE(mesh.bounds(min_m, max_m));
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_NEAR(min_m[axis], expected_min_m[axis], tolerance_m) << "axis " << axis;
    EXPECT_NEAR(max_m[axis], expected_max_m[axis], tolerance_m) << "axis " << axis;
  }
}

void
expectValidIndices(const TriangleMesh& mesh)
{
  for (const Eigen::Vector3i& triangle : mesh.triangles)
    for (int corner = 0; corner < 3; ++corner) {
      ASSERT_GE(triangle[corner], 0);
      ASSERT_LT(triangle[corner], static_cast<int>(mesh.vertices_model_m.size()));
    }
}

constexpr int kAnyLine = -1;

/** Runs `load` and checks that it throws InputError about `file_name` at `line` (0: no line, kAnyLine: do not
 * check) whose message contains `problem_part`. */
void
expectInputError(const std::function<void()>& load, const std::string& file_name, int line,
                 const std::string& problem_part)
{
  try {
    load();
    ADD_FAILURE() << "no InputError for " << file_name;
  } catch (const InputError& error) {
    const std::string message = error.what();
    EXPECT_NE(error.path().find(file_name), std::string::npos) << message;
    if (line != kAnyLine) {
      EXPECT_EQ(error.line(), line) << message;
    }
    if (std::getenv("PRINT_INPUT_ERRORS") != nullptr)
      std::cout << "  InputError: " << message << std::endl;
    const std::string location = file_name + (line > 0 ? ":" + std::to_string(line) + ":" : std::string(":"));
    EXPECT_NE(message.find(location), std::string::npos) << message;
    EXPECT_NE(error.problem().find(problem_part), std::string::npos) << message;
  } catch (const std::exception& error) {
    ADD_FAILURE() << "expected InputError for " << file_name << ", got " << error.what();
  }
}

// --- the real ViSP models -------------------------------------------------------------------------------------------

TEST(CaoModel, CastleSimuChateauLoadsFloorAndTowerThroughIncludes)
{
  // chateau.cao holds nothing itself and loads chateau_parts/chateau_floor.cao (one face of 6 points: 4 triangles)
  // and chateau_parts/chateau_tower.cao (4 faces of 4 points: 8 triangles).
  const TriangleMesh mesh = loadCadModel(vispFile("mbt-depth/Castle-simu/Models/chateau.cao"));
  expectValidIndices(mesh);
  EXPECT_EQ(mesh.numTriangles(), 12u);
  EXPECT_EQ(mesh.vertices_model_m.size(), 14u); // 6 floor points + 8 tower points
  // Extremes of the point lists: x from floor points 0/5 and tower points 2/3, y from floor point 2 and the tower
  // top, z from floor point 3 and the tower front.
  expectBounds(mesh, {-0.14487, 0.08069, -0.10100}, {0.040560, 0.17876, 0.03900}, 1e-6);
}

TEST(CaoModel, CastleSimuFloorIsConcaveAndItsTrianglesStayInside)
{
  // Points 2 and 4 of the floor are reflex corners; a triangulation that leaves the outline would cover more area
  // than the polygon or flip a triangle. The shoelace area of the outline in the x-z plane is 0.0086074281 m^2.
  const TriangleMesh floor = loadCaoModel(vispFile("mbt-depth/Castle-simu/Models/chateau_parts/chateau_floor.cao"));
  ASSERT_EQ(floor.numTriangles(), 4u);
  EXPECT_NEAR(surfaceArea_m2(floor), 0.0086074281, 2e-6); // point 2 sits 0.07 mm off the plane
  for (std::size_t i = 0; i < floor.numTriangles(); ++i)
    EXPECT_GT(triangleNormal(floor, i).y(), 0.99) << "triangle " << i;
}

TEST(CaoModel, CastleSimuCube)
{
  const TriangleMesh mesh = loadCaoModel(vispFile("mbt-depth/Castle-simu/Models/cube.cao"));
  expectValidIndices(mesh);
  EXPECT_EQ(mesh.numTriangles(), 8u); // 4 faces of 4 points; the cube's other two faces are not modelled
  EXPECT_EQ(mesh.vertices_model_m.size(), 10u);
  expectBounds(mesh, Eigen::Vector3d::Constant(-0.05), Eigen::Vector3d::Constant(0.05), 1e-7);
  EXPECT_NEAR(surfaceArea_m2(mesh), 4 * 0.01, 1e-7);
  // ViSP winds faces counter-clockwise seen from outside: the "front" face (y = 0.05) faces +y.
  EXPECT_GT(triangleNormal(mesh, 0).y(), 0.999);
}

TEST(CaoModel, CastelChateauLoadsFourParts)
{
  // floor (6 points: 4 triangles) + tower (4 quads: 8) + front door (6 points: 4) + slope (1 quad: 2).
  const TriangleMesh mesh = loadCaoModel(vispFile("mbt-depth/castel/chateau.cao"));
  expectValidIndices(mesh);
  EXPECT_EQ(mesh.numTriangles(), 18u);
  EXPECT_EQ(mesh.vertices_model_m.size(), 24u); // 6 + 8 + 6 + 4
  // x from this floor's points 0/5 (moved to -0.14987) and the slope, y from the slope's bottom and the tower top,
  // z from floor point 3 and the slope's bottom.
  expectBounds(mesh, {-0.14987, 0.00676, -0.10100}, {0.07855, 0.17876, 0.11850}, 1e-6);
}

TEST(CaoModel, VispCubeAndCylinder)
{
  // 6 quads (12 triangles) and one cylinder of radius 0.04 (64 triangles) along z from (-0.17, -0.03, 0).
  const TriangleMesh mesh = loadCaoModel(vispFile("mbt/cube_and_cylinder.cao"));
  expectValidIndices(mesh);
  EXPECT_EQ(mesh.numTriangles(), 12u + 64u);
  expectBounds(mesh, {-0.170 - 0.04, -0.030 - 0.04, 0.0}, {0.0, 0.084, 0.250}, 1e-6);
}

TEST(CaoModel, VispWindowsLineEndingsAndMissingFinalNewline)
{
  // A cylinder (64 triangles) and a circle (32 triangles), one file with CRLF line ends and no final line end.
  const TriangleMesh crlf = loadCaoModel(vispFile("mbt-cao/cylinder_cao_model_windows_line_ending.cao"));
  const TriangleMesh lf = loadCaoModel(vispFile("mbt-cao/cylinder_cao_model_linux_line_ending.cao"));
  EXPECT_EQ(crlf.numTriangles(), 96u);
  EXPECT_EQ(lf.numTriangles(), 96u);
  EXPECT_EQ(crlf.vertices_model_m, lf.vertices_model_m);
  expectBounds(crlf, {-1.0, -1.0, -1.0}, {1.0, 1.0, 1.0}, 1e-6);
}

TEST(CadModelIo, CastleSimuVrmlLoadsAndIsComparedWithTheCao)
{
  const TriangleMesh vrml = loadCadModel(vispFile("mbt-depth/Castle-simu/Models/chateau.wrl"));
  const TriangleMesh cao = loadCadModel(vispFile("mbt-depth/Castle-simu/Models/chateau.cao"));
  expectValidIndices(vrml);
  EXPECT_GT(vrml.numTriangles(), 0u);
  Eigen::Vector3f vrml_min_m, vrml_max_m, cao_min_m, cao_max_m;
  ASSERT_TRUE(vrml.bounds(vrml_min_m, vrml_max_m));
  ASSERT_TRUE(cao.bounds(cao_min_m, cao_max_m));
  std::cout << "Castle-simu chateau.wrl: " << vrml.numTriangles() << " triangles, " << vrml.vertices_model_m.size()
            << " vertices, bounds [" << vrml_min_m.transpose() << "] .. [" << vrml_max_m.transpose() << "] m\n"
            << "Castle-simu chateau.cao: " << cao.numTriangles() << " triangles, bounds [" << cao_min_m.transpose()
            << "] .. [" << cao_max_m.transpose() << "] m\n"
            << "wrl extends beyond the cao by (min side) [" << (cao_min_m - vrml_min_m).transpose()
            << "] and (max side) [" << (vrml_max_m - cao_max_m).transpose() << "] m" << std::endl;
  // The same scene in the same frame: four of the six extremes agree within 0.1 mm ...
  EXPECT_NEAR(vrml_min_m.x(), cao_min_m.x(), 1e-4);
  EXPECT_NEAR(vrml_max_m.x(), cao_max_m.x(), 1e-4);
  EXPECT_NEAR(vrml_max_m.y(), cao_max_m.y(), 1e-4);
  EXPECT_NEAR(vrml_min_m.z(), cao_min_m.z(), 1e-4);
  // ... but the VRML scene holds more than the tracked .cao model: the front door below the floor level (y down to
  // 0.0278 m, like castel's chateau_front_door.cao) and parts in front of the tower (z up to 0.072 m).
  EXPECT_NEAR(vrml_min_m.y(), 0.02776, 1e-4);
  EXPECT_NEAR(vrml_max_m.z(), 0.072, 1e-4);
}

// --- the unit cube in every VTK format ------------------------------------------------------------------------------

class UnitCubeFormats : public ::testing::TestWithParam<std::string>
{
};

TEST_P(UnitCubeFormats, TwelveOutwardTrianglesWithUnitBounds)
{
  const TriangleMesh mesh = loadCadModel(fixture(GetParam()));
  expectValidIndices(mesh);
  EXPECT_EQ(mesh.numTriangles(), 12u);
  // The .vtk file adds a point at (5, 5, 5) used only by a vertex and a line cell: it must not widen the bounds.
  EXPECT_EQ(mesh.vertices_model_m.size(), 8u);
  expectBounds(mesh, Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), 1e-7);
  EXPECT_NEAR(surfaceArea_m2(mesh), 6.0, 1e-6);
  EXPECT_NEAR(signedVolume_m3(mesh), 1.0, 1e-6); // winding kept: counter-clockwise from outside
}

INSTANTIATE_TEST_SUITE_P(CadModelIo, UnitCubeFormats,
                         ::testing::Values("unit_cube.ply", "unit_cube.stl", "unit_cube.obj", "unit_cube.vtk",
                                           "unit_cube.vtp"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param.substr(info.param.find('.') + 1);
                         });

// STL is read by the library itself (model/stl_reader.h): binary by its exact size, ASCII otherwise.

/** A binary STL of `triangles` (9 floats each: three corners), the 80-byte header starting with `header_text`. */
std::string
binaryStl(const std::string& header_text, const std::vector<std::array<float, 9>>& triangles)
{
  std::string bytes(80, ' ');
  bytes.replace(0, header_text.size(), header_text);
  const std::uint32_t count = static_cast<std::uint32_t>(triangles.size());
  bytes.append(reinterpret_cast<const char*>(&count), 4);
  for (const std::array<float, 9>& corners : triangles) {
    const float normal[3] = {0.0f, 0.0f, 1.0f};
    bytes.append(reinterpret_cast<const char*>(normal), 12);
    bytes.append(reinterpret_cast<const char*>(corners.data()), 36);
    bytes.append(2, '\0');
  }
  return bytes;
}

TEST(StlReader, BinaryIsToldByItsExactSizeEvenWhenTheHeaderStartsWithSolid)
{
  TemporaryDirectory directory;
  // Two triangles sharing an edge: 4 distinct vertices after merging; exporters often write "solid" into the header.
  const std::vector<std::array<float, 9>> square = {{0, 0, 0, 1, 0, 0, 1, 1, 0}, {0, 0, 0, 1, 1, 0, 0, 1, 0}};
  const TriangleMesh mesh = loadCadModel(directory.write("square.stl", binaryStl("solid exported by CAD", square)), 0.5);
  ASSERT_EQ(mesh.numTriangles(), 2u);
  EXPECT_EQ(mesh.vertices_model_m.size(), 4u);
  expectBounds(mesh, Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.5, 0.5, 0), 0.0);
  // One byte short: not a binary STL, and "solid exported..." is no ASCII STL either.
  std::string truncated = binaryStl("solid exported by CAD", square);
  truncated.pop_back();
  expectInputError([&] { loadCadModel(directory.write("truncated.stl", truncated)); }, "truncated.stl", 1,
                   "ASCII STL: expected 'facet' or 'endsolid', got the end of the file");
  std::string no_solid = binaryStl("exported by CAD", square);
  no_solid.pop_back();
  expectInputError([&] { loadCadModel(directory.write("no_solid.stl", no_solid)); }, "no_solid.stl", 0,
                   "announces 2 triangles, which take 84 + 50 * 2 = 184 bytes, but the file has 183 (truncated?)");
  const std::vector<std::array<float, 9>> infinite = {{0, 0, 0, 1, 0, 0, 1, std::numeric_limits<float>::infinity(), 0}};
  expectInputError([&] { loadCadModel(directory.write("infinite.stl", binaryStl("", infinite))); }, "infinite.stl", 0,
                   "binary triangle 0: a vertex coordinate is not a finite number");
}

TEST(StlReader, AsciiSolidsFollowOneAnotherAndEveryFacetIsATriangle)
{
  TemporaryDirectory directory;
  const std::string facet = "facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n  vertex 1 1 0\n"
                            " endloop\nendfacet\n";
  const std::string degenerate = "facet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 0 0 0\n  vertex 1 1 0\n"
                                 " endloop\nendfacet\n";
  const std::string two_solids = "solid a\n" + facet + degenerate + "endsolid a\nsolid b\n" + facet + "endsolid b\n";
  const TriangleMesh mesh = loadCadModel(directory.write("two.stl", two_solids));
  EXPECT_EQ(mesh.numTriangles(), 2u); // the degenerate facet dropped; the repeated one kept, on the same 3 vertices
  EXPECT_EQ(mesh.vertices_model_m.size(), 3u);
  const std::string quad = "solid q\nfacet normal 0 0 1\n outer loop\n  vertex 0 0 0\n  vertex 1 0 0\n"
                           "  vertex 1 1 0\n  vertex 0 1 0\n endloop\nendfacet\nendsolid q\n";
  expectInputError([&] { loadCadModel(directory.write("quad.stl", quad)); }, "quad.stl", 7,
                   "a facet with more than three vertices");
  std::string nan_facet = facet;
  nan_facet.replace(nan_facet.find("vertex 1 0 0"), 12, "vertex 1 nan 0");
  expectInputError([&] { loadCadModel(directory.write("nan.stl", "solid n\n" + nan_facet)); }, "nan.stl", 5,
                   "vertex coordinate 'nan' is not a finite number");
  expectInputError([&] { loadCadModel(directory.write("cut.stl", "solid c\n" + facet.substr(0, 40))); }, "cut.stl", 4,
                   "vertex coordinate expected, got the end of the file (truncated?)");
  const std::string only_degenerate = "solid d\n" + degenerate + "endsolid\n";
  expectInputError([&] { loadCadModel(directory.write("only_degenerate.stl", only_degenerate)); },
                   "only_degenerate.stl", 0, "no triangles with three distinct vertices (1 degenerate)");
}

TEST(CadModelIo, ExtensionIsCaseInsensitive)
{
  TemporaryDirectory directory;
  std::ifstream original(fixture("unit_cube.ply"), std::ios::binary);
  const std::string content((std::istreambuf_iterator<char>(original)), std::istreambuf_iterator<char>());
  const TriangleMesh mesh = loadCadModel(directory.write("CUBE.PlY", content));
  EXPECT_EQ(mesh.numTriangles(), 12u);
}

TEST(CadModelIo, UnitScaleScalesBounds)
{
  for (const std::string name : {"unit_cube.stl", "unit_cube.ply"}) {
    const TriangleMesh mesh = loadCadModel(fixture(name), 0.001);
    EXPECT_EQ(mesh.numTriangles(), 12u);
    expectBounds(mesh, Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(0.001), 1e-9);
  }
  const TriangleMesh cao = loadCadModel(vispFile("mbt-depth/Castle-simu/Models/chateau.cao"), 1000.0);
  expectBounds(cao, {-144.87, 80.69, -101.00}, {40.560, 178.76, 39.00}, 1e-3);
}

TEST(CadModelIo, VrmlTransformIsAppliedToItsShape)
{
  // The cube [0,1]^3 inside Transform { translation 1 2 3 scale 2 2 2 }.
  const TriangleMesh mesh = loadCadModel(fixture("unit_cube_transformed.wrl"));
  EXPECT_EQ(mesh.numTriangles(), 12u);
  expectBounds(mesh, {1.0, 2.0, 3.0}, {3.0, 4.0, 5.0}, 1e-6);
  EXPECT_NEAR(signedVolume_m3(mesh), 8.0, 1e-5);
  // The unit scale applies to the whole file, translations included.
  const TriangleMesh millimetres = loadCadModel(fixture("unit_cube_transformed.wrl"), 0.001);
  expectBounds(millimetres, {0.001, 0.002, 0.003}, {0.003, 0.004, 0.005}, 1e-9);
}

TEST(CadModelIo, VrmlTransformsThatVtkWouldMisapplyAreRefused)
{
  // VTK 9.1's importer drops Transform rotations and applies scale and translation in the order written.
  TemporaryDirectory dir;
  const std::string shape = "  children [ Shape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0, 1 0 0, "
                            "0 1 0 ] } coordIndex [ 0, 1, 2, -1 ] } } ]\n}\n";
  const std::string rotated = dir.write(
      "rotated.wrl", "#VRML V2.0 utf8\nTransform {\n  translation 1 2 3\n  rotation 0 0 1\n    1.5708\n" + shape);
  expectInputError([&] { loadCadModel(rotated); }, "rotated.wrl", 4, "rotation with a non-zero angle");
  const std::string scaled_first =
      dir.write("scaled_first.wrl", "#VRML V2.0 utf8\nTransform {\n  scale 2 2 2\n  translation 1 2 3\n" + shape);
  expectInputError([&] { loadCadModel(scaled_first); }, "scaled_first.wrl", 4, "translation after a non-unit scale");
  // A zero rotation and a unit scale change nothing and are accepted.
  const std::string harmless = dir.write(
      "harmless.wrl", "#VRML V2.0 utf8\nTransform {\n  scale 1 1 1 rotation 0 0 1 0\n  translation 1 2 3\n" + shape);
  expectBounds(loadCadModel(harmless), {1.0, 2.0, 3.0}, {2.0, 3.0, 3.0}, 1e-6);
}

TEST(CadModelIo, CompositeModelPlacesEachScaledPart)
{
  CadModelPart small_cube;
  small_cube.path = fixture("unit_cube.ply");
  small_cube.unit_scale_m_per_unit = 0.5;
  small_cube.model_from_part.translation() = Eigen::Vector3d(2.0, 0.0, 0.0);
  CadModelPart turned_cube;
  turned_cube.path = fixture("unit_cube.stl");
  turned_cube.unit_scale_m_per_unit = 0.001; // a "millimetre" file: scaled before it is placed
  turned_cube.model_from_part =
      Eigen::Translation3d(0.0, 0.0, 1.0) * Eigen::AngleAxisd(kPi / 2, Eigen::Vector3d::UnitZ());

  const TriangleMesh model = loadCadModel(std::vector<CadModelPart>{small_cube, turned_cube});
  const TriangleMesh small_alone = loadCadModel(small_cube.path, small_cube.unit_scale_m_per_unit);
  const TriangleMesh turned_alone = loadCadModel(turned_cube.path, turned_cube.unit_scale_m_per_unit);
  expectValidIndices(model);
  ASSERT_EQ(model.numTriangles(), 24u);
  ASSERT_EQ(model.vertices_model_m.size(), 16u);
  for (std::size_t i = 0; i < 8; ++i) {
    const Eigen::Vector3d expected_small = small_alone.vertices_model_m[i].cast<double>() + Eigen::Vector3d(2, 0, 0);
    EXPECT_TRUE(model.vertices_model_m[i].cast<double>().isApprox(expected_small, 1e-6)) << i;
    // (x, y, z) -> (-y, x, z + 1)
    const Eigen::Vector3f& v = turned_alone.vertices_model_m[i];
    EXPECT_NEAR(model.vertices_model_m[8 + i].x(), -v.y(), 1e-7) << i;
    EXPECT_NEAR(model.vertices_model_m[8 + i].y(), v.x(), 1e-7) << i;
    EXPECT_NEAR(model.vertices_model_m[8 + i].z(), v.z() + 1.0, 1e-7) << i;
  }
  EXPECT_EQ(model.triangles[12], turned_alone.triangles[0] + Eigen::Vector3i::Constant(8));
  expectBounds(model, {-0.001, 0.0, 0.0}, {2.5, 0.5, 1.001}, 1e-7);
}

TEST(CadModelIo, CompositeModelRejectsAnEmptyListAndBadParts)
{
  expectInputError([] { loadCadModel(std::vector<CadModelPart>{}); }, "(composite model)", 0, "no model parts");
  CadModelPart missing;
  missing.path = fixture("no_such_part.stl");
  expectInputError([&] { loadCadModel(std::vector<CadModelPart>{missing}); }, "no_such_part.stl", 0, "does not exist");
  CadModelPart not_finite;
  not_finite.path = fixture("unit_cube.stl");
  not_finite.model_from_part.translation().x() = std::nan("");
  expectInputError([&] { loadCadModel(std::vector<CadModelPart>{not_finite}); }, "unit_cube.stl", 0, "not finite");
}

// --- the .cao reader in detail
// ----------------------------------------------------------------------------------------

TEST(CaoModel, FaceFromUnorderedSegmentsIsChainedIntoTheSquare)
{
  const TriangleMesh mesh = loadCaoModel(fixture("square_from_segments.cao"));
  ASSERT_EQ(mesh.numTriangles(), 2u);
  EXPECT_NEAR(surfaceArea_m2(mesh), 1.0, 1e-7);
  // Walked from segment 1 (point 0 -> 1): counter-clockwise seen from +z.
  EXPECT_NEAR(triangleNormal(mesh, 0).z(), 1.0, 1e-7);
  EXPECT_NEAR(triangleNormal(mesh, 1).z(), 1.0, 1e-7);
  expectBounds(mesh, Eigen::Vector3d::Zero(), {1.0, 1.0, 0.0}, 1e-7);
}

TEST(CaoModel, CylinderAndCircleAreTessellated)
{
  const TriangleMesh mesh = loadCaoModel(fixture("cylinder_and_circle.cao"));
  expectValidIndices(mesh);
  ASSERT_EQ(mesh.numTriangles(), 64u + 32u); // 32 side quads, 32 disc triangles
  expectBounds(mesh, {-0.5, -0.5, 0.0}, {0.5, 0.5, 2.0}, 1e-6);
  // The inscribed 32-gon: side = 32 chords * height, disc = 32 * r^2 sin(2 pi / 32) / 2.
  const double chord_m = 2.0 * 0.5 * std::sin(kPi / 32);
  const double disc_m2 = 16.0 * 0.25 * std::sin(2.0 * kPi / 32);
  EXPECT_NEAR(surfaceArea_m2(mesh), 32 * chord_m * 2.0 + disc_m2, 1e-5);
  for (std::size_t i = 0; i < 64; ++i) { // the side faces away from the axis
    const Eigen::Vector3i& t = mesh.triangles[i];
    const Eigen::Vector3d centroid =
        (mesh.vertices_model_m[t[0]] + mesh.vertices_model_m[t[1]] + mesh.vertices_model_m[t[2]]).cast<double>() / 3;
    EXPECT_GT(triangleNormal(mesh, i).dot(Eigen::Vector3d(centroid.x(), centroid.y(), 0.0).normalized()), 0.99);
  }
  for (std::size_t i = 64; i < 96; ++i) // the disc faces along (p1 - centre) x (p2 - centre) = +z
    EXPECT_NEAR(triangleNormal(mesh, i).z(), 1.0, 1e-6);
}

TEST(CaoModel, RelativeIncludesWithPlacements)
{
  // assembly.cao -> parts/pair.cao -> square.cao twice (once moved by 2 along x), and parts/square.cao turned by
  // 90 degrees about z and lifted by 5: (x, y) -> (-y, x).
  const TriangleMesh mesh = loadCaoModel(fixture("includes/assembly.cao"));
  ASSERT_EQ(mesh.numTriangles(), 6u);
  expectBounds(mesh, {-1.0, 0.0, 0.0}, {3.0, 1.0, 5.0}, 1e-6);
  EXPECT_NEAR(surfaceArea_m2(mesh), 3.0, 1e-6);
  Eigen::Vector3f lifted_min(1e9f, 1e9f, 1e9f), lifted_max(-1e9f, -1e9f, -1e9f);
  for (const Eigen::Vector3f& vertex : mesh.vertices_model_m)
    if (vertex.z() > 4.0f) {
      lifted_min = lifted_min.cwiseMin(vertex);
      lifted_max = lifted_max.cwiseMax(vertex);
    }
  EXPECT_TRUE(lifted_min.isApprox(Eigen::Vector3f(-1.0f, 0.0f, 5.0f), 1e-6f)) << lifted_min.transpose();
  EXPECT_TRUE(lifted_max.isApprox(Eigen::Vector3f(0.0f, 1.0f, 5.0f), 1e-6f)) << lifted_max.transpose();
}

TEST(CaoModel, IncludeCycleIsAnError)
{
  expectInputError([] { loadCaoModel(fixture("include_cycle_a.cao")); }, "include_cycle_b.cao", 3, "include cycle");
  TemporaryDirectory directory;
  const std::string self = directory.write("self.cao", "V1\nload(\"./self.cao\")\n0\n0\n0\n0\n");
  expectInputError([&] { loadCaoModel(self); }, "self.cao", 2, "include cycle");
}

// --- bad input
// ----------------------------------------------------------------------------------------------------------

/** A valid body after "V1": three points, no segments, one triangle. */
const std::string kTriangleBody = "3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n3 0 1 2\n0\n0\n";

TEST(CaoModel, MalformedContentNamesFileAndLine)
{
  TemporaryDirectory dir;
  struct Case
  {
    std::string name, content;
    int line;
    std::string problem;
  };
  const std::vector<Case> cases = {
      {"no_header.cao", "# comment\n3\n0 0 0\n", 2, "expected the header 'V1'"},
      {"only_comments.cao", "# nothing\n\n   # at all\n", 0, "only comments"},
      {"letters_in_point.cao", "V1\n3\n0 0 0\n1 zero 0\n0 1 0\n0\n0\n1\n3 0 1 2\n", 4, "'zero' is not a number"},
      {"two_coordinates.cao", "V1\n3\n0 0 0\n1 0\n0 1 0\n0\n0\n1\n3 0 1 2\n", 4, "3 coordinates"},
      {"count_beyond_end.cao", "V1\n5\n0 0 0\n1 0 0\n", 2, "announces 5 points but the file ends after 2"},
      {"count_too_large.cao", "V1\n4\n0 0 0\n1 0 0\n0 1 0\n0\n0\n0\n1\n3 0 1 2\n", 6, "point 4 of the 4"},
      {"face_count_beyond_end.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n2\n3 0 1 2\n", 8, "announces 2 face"},
      {"index_out_of_range.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n3 0 1 3\n", 9, "out of range"},
      {"negative_index.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n3 0 -1 2\n", 9, "out of range"},
      {"fractional_index.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n3 0 1.5 2\n", 9, "not an integer"},
      {"two_point_face.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n2 0 1\n", 9, "at least 3"},
      {"face_lists_too_few.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n4 0 1 2\n", 9, "announces 4 points"},
      {"face_lists_too_many.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n3 0 1 2 0\n", 9, "unexpected '0'"},
      {"negative_count.cao", "V1\n-3\n", 2, "non-negative integer"},
      {"open_segments.cao", "V1\n4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n3\n0 1\n1 2\n2 3\n1\n3 0 1 2\n0\n0\n0\n", 12,
       "do not close"},
      {"segment_out_of_range.cao", "V1\n2\n0 0 0\n1 0 0\n1\n0 2\n", 6, "out of range"},
      {"face_segment_out_of_range.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n1\n0 1\n1\n3 0 1 2\n", 9, "segment index 1"},
      {"bad_cylinder.cao", "V1\n2\n0 0 0\n0 0 1\n0\n0\n0\n1\n0 1 -0.5\n", 9, "radius"},
      {"cylinder_without_length.cao", "V1\n2\n0 0 0\n0 0 0\n0\n0\n0\n1\n0 1 0.5\n", 9, "coincide"},
      {"collinear_circle.cao", "V1\n3\n0 0 0\n1 0 0\n2 0 0\n0\n0\n0\n0\n1\n0.5 0 1 2\n", 11, "one line"},
      {"trailing_content.cao", "V1\n" + kTriangleBody + "7\n", 12, "after the circles section"},
      {"missing_include.cao", "V1\nload(\"nowhere/part.cao\")\n" + kTriangleBody, 2, "does not exist"},
      {"unknown_load_parameter.cao", "V1\nload(\"x.cao\", scale=[1; 1; 1])\n" + kTriangleBody, 2,
       "unknown load() parameter 'scale'"},
      {"bad_load_vector.cao", "V1\nload(\"x.cao\", t=[1; 2])\n" + kTriangleBody, 2, "needs 3 values"},
      {"unquoted_load.cao", "V1\nload(x.cao)\n" + kTriangleBody, 2, "double quotes"},
      {"no_triangles.cao", "V1\n2\n0 0 0\n1 0 0\n1\n0 1\n0\n0\n0\n0\n", 0, "contains no triangles"},
  };
  for (const Case& test_case : cases) {
    SCOPED_TRACE(test_case.name);
    const std::string path = dir.write(test_case.name, test_case.content);
    expectInputError([&] { loadCaoModel(path); }, test_case.name, test_case.line, test_case.problem);
  }
}

TEST(CaoModel, ErrorInAnIncludedFileNamesThatFile)
{
  TemporaryDirectory dir;
  dir.write("parts/broken.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n3 0 1 9\n");
  const std::string top = dir.write("top.cao", "V1\nload(\"parts/broken.cao\")\n0\n0\n0\n0\n");
  expectInputError([&] { loadCaoModel(top); }, "broken.cao", 9, "out of range");
}

TEST(CaoModel, CylinderAndCircleSectionsMayBeMissingAtTheEnd)
{
  TemporaryDirectory dir;
  const std::string path = dir.write("old_style.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n3 0 1 2 # the end\n");
  EXPECT_EQ(loadCaoModel(path).numTriangles(), 1u);
}

TEST(CadModelIo, MissingEmptyDirectoryAndUnsupportedFiles)
{
  TemporaryDirectory dir;
  for (const std::string extension : {".cao", ".stl", ".ply", ".obj", ".vtk", ".vtp", ".wrl"}) {
    SCOPED_TRACE(extension);
    expectInputError([&] { loadCadModel(dir.path("missing" + extension)); }, "missing" + extension, 0,
                     "does not exist");
    const std::string empty = dir.write("empty" + extension, "");
    expectInputError([&] { loadCadModel(empty); }, "empty" + extension, 0, "file is empty");
    fs::create_directories(dir.path("folder" + extension));
    expectInputError([&] { loadCadModel(dir.path("folder" + extension)); }, "folder" + extension, 0, "is a directory");
  }
  const std::string unsupported = dir.write("model.step", "ISO-10303-21;\n");
  expectInputError([&] { loadCadModel(unsupported); }, "model.step", 0, "unsupported model file extension '.step'");
  expectInputError([&] { loadCadModel(fixture("unit_cube.stl"), 0.0); }, "unit_cube.stl", 0, "unit scale");
  expectInputError([&] { loadCadModel(fixture("unit_cube.stl"), -1.0); }, "unit_cube.stl", 0, "unit scale");
  expectInputError([&] { loadCaoModel(fixture("square_from_segments.cao"), std::nan("")); }, "square_from_segments.cao",
                   0, "unit scale");
}

TEST(CadModelIo, UnreadableFileIsAnError)
{
  TemporaryDirectory dir;
  const std::string path = dir.write("locked.stl", "solid x\nendsolid x\n");
  fs::permissions(path, fs::perms::none);
  if (std::ifstream(path).good())
    GTEST_SKIP() << "running with privileges that read any file";
  expectInputError([&] { loadCadModel(path); }, "locked.stl", 0, "cannot be opened");
}

/** A binary STL of `announced` triangles that holds only `present` of them. */
std::string
binaryStl(std::uint32_t announced, std::uint32_t present)
{
  std::string data(80, ' ');
  data.replace(0, 18, "binary test header");
  data.append(reinterpret_cast<const char*>(&announced), 4);
  for (std::uint32_t i = 0; i < present; ++i) {
    const float values[12] = {0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0};
    data.append(reinterpret_cast<const char*>(values), sizeof(values));
    data.append(2, '\0');
  }
  return data;
}

TEST(CadModelIo, BinaryStlIsReadAndATruncatedOneIsAnError)
{
  TemporaryDirectory dir;
  const TriangleMesh complete = loadCadModel(dir.write("complete.stl", binaryStl(3, 3)));
  EXPECT_EQ(complete.numTriangles(), 3u);
  expectBounds(complete, Eigen::Vector3d::Zero(), {1.0, 1.0, 0.0}, 1e-7);

  const std::string truncated = dir.write("truncated.stl", binaryStl(12, 2));
  expectInputError([&] { loadCadModel(truncated); }, "truncated.stl", 0, "");
  const std::string header_only = dir.write("header_only.stl", binaryStl(12, 0).substr(0, 50));
  expectInputError([&] { loadCadModel(header_only); }, "header_only.stl", 0, "");
}

TEST(CadModelIo, GarbageAndTruncatedFilesThrowInsteadOfCrashing)
{
  TemporaryDirectory dir;
  std::mt19937 random(42);
  std::string noise(4096, '\0');
  for (char& byte : noise)
    byte = static_cast<char>(random() & 0xff);
  const std::string truncated_binary_ply = "ply\nformat binary_little_endian 1.0\nelement vertex 1000\n"
                                           "property float x\nproperty float y\nproperty float z\n"
                                           "element face 2000\nproperty list uchar int vertex_indices\n"
                                           "end_header\n" +
                                           std::string(100, '\x01');
  const std::vector<std::pair<std::string, std::string>> files = {
      {"noise.ply", noise},
      {"noise.stl", noise},
      {"noise.obj", noise},
      {"noise.vtk", noise},
      {"noise.vtp", noise},
      {"noise.wrl", noise},
      {"noise.cao", noise},
      {"text.ply", "this is not a model\n"},
      {"text.stl", "solid broken\n  facet normal 0 0 1\n    outer loop\n      vertex 0 0\n"},
      {"text.vtk", "# vtk DataFile Version 3.0\nbroken\nASCII\nDATASET POLYDATA\nPOINTS 8 float\n0 0 0\n"},
      {"text.vtp", "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"8\""},
      {"text.wrl", "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet { coord Coordinate { point [ 0 0 0,"},
      {"truncated_binary.ply", truncated_binary_ply},
  };
  for (const auto& [name, content] : files) {
    SCOPED_TRACE(name);
    const std::string path = dir.write(name, content);
    // Where the checks know the line (the header of a PLY, the bracket of a VRML file) they say so.
    expectInputError([&] { loadCadModel(path); }, name, kAnyLine, "");
  }
}

TEST(CadModelIo, LegacyVtkThatIsNotPolyDataIsAnError)
{
  TemporaryDirectory dir;
  const std::string path = dir.write("grid.vtk", "# vtk DataFile Version 3.0\ntetrahedron\nASCII\n"
                                                 "DATASET UNSTRUCTURED_GRID\nPOINTS 4 float\n"
                                                 "0 0 0\n1 0 0\n0 1 0\n0 0 1\nCELLS 1 5\n4 0 1 2 3\n"
                                                 "CELL_TYPES 1\n10\n");
  expectInputError([&] { loadCadModel(path); }, "grid.vtk", 0, "vtkUnstructuredGrid");
}

// --- command-line part descriptions
// -------------------------------------------------------------------------------------

TEST(CadModelPartSpec, PathOnly)
{
  const CadModelPart part = parseCadModelPart("models/castle.stl");
  EXPECT_EQ(part.path, "models/castle.stl");
  EXPECT_TRUE(part.model_from_part.matrix().isIdentity(0.0));
  EXPECT_EQ(part.unit_scale_m_per_unit, 1.0);
}

TEST(CadModelPartSpec, PlacementAndScale)
{
  // Turned by 90 degrees about z, typed to four digits, and moved by 25 cm along x.
  const CadModelPart part =
      parseCadModelPart("tower.ply@0.0000,-1.0000,0,0.25,1,0.0001,0,0,0,0,1,-0.5,0,0,0,1@scale=0.001");
  EXPECT_EQ(part.path, "tower.ply");
  EXPECT_DOUBLE_EQ(part.unit_scale_m_per_unit, 0.001);
  EXPECT_TRUE(part.model_from_part.translation().isApprox(Eigen::Vector3d(0.25, 0.0, -0.5)));
  const Eigen::Matrix3d rotation = part.model_from_part.linear();
  EXPECT_NEAR((rotation.transpose() * rotation - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12); // re-orthonormalised
  EXPECT_NEAR((rotation * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-4);
  const CadModelPart scaled = parseCadModelPart("bracket.obj@scale=2.5e-2");
  EXPECT_EQ(scaled.path, "bracket.obj");
  EXPECT_DOUBLE_EQ(scaled.unit_scale_m_per_unit, 0.025);
  EXPECT_TRUE(scaled.model_from_part.matrix().isIdentity(0.0));
}

TEST(CadModelPartSpec, MalformedSpecsAreInputErrors)
{
  const std::string identity = "1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"@" + identity, "names no file"},
      {"a.stl@", "empty field"},
      {"a.stl@1,0,0,0,0,1,0,0,0,0,1,0,0,0,0", "has 15 numbers"},
      {"a.stl@1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1,0", "has 17 numbers"},
      {"a.stl@1,0,0,0,0,1,0,0,0,0,1,0,0,0,x,1", "'x' in the placement is not a number"},
      {"a.stl@2,0,0,0,0,2,0,0,0,0,2,0,0,0,0,1", "not a rotation"},
      {"a.stl@-1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1", "not a rotation"},
      {"a.stl@1,0,0,0,0,1,0,0,0,0,1,0,0,0,1,1", "last row"},
      {"a.stl@scale=0", "not a positive number"},
      {"a.stl@scale=mm", "not a positive number"},
      {"a.stl@scale=1@scale=2", "given twice"},
      {"a.stl@" + identity + "@" + identity, "given twice"},
      {"a.stl@1,0,0,1e300,0,1,0,0,0,0,1,0,0,0,0,1", "more than 1e6 m (max_pose_translation_m)"},
  };
  for (const auto& test_case : cases) {
    // Named copies, not a structured binding: a lambda may capture those only from C++20 on (clang refuses it).
    const std::string spec = test_case.first, problem = test_case.second;
    SCOPED_TRACE(spec);
    expectInputError([&] { parseCadModelPart(spec); }, spec, 0, problem);
  }
}

} // namespace
