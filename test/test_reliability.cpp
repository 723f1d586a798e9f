// Regression tests for the reproducers of bad input in test/data/reliability (and, when present beside the
// repository, ../shared/reliability, where the larger ones live): files that crashed, hung or allocated gigabytes in
// the readers, and the tracking faults of the same issue. Each must now end in an InputError naming the file and the
// problem, or for the tracking faults in a flagged frame. Reproducers too large for the repository are generated.

#include "test_support.h"
#include "tracker_test_support.h"

// The child-process boundary of the model readers (private; its answer to a reader out of memory is tested here).
#include "../pcl_cad_tracking/src/common/isolated_reader.h"

#include <pcl/cad_tracking/evaluation/tracking_evaluation.h>
#include <pcl/cad_tracking/io/camera_intrinsics_io.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>
#include <pcl/cad_tracking/tracker/frame_to_frame_tracker.h>

#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <cstdint>
#include <future>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::test::contains;
using pcl::cad_tracking::test::expectInputError;

namespace {

namespace fs = std::filesystem;

/** The process's peak resident set so far. The reproducers of the caps cost 1.2 to 3.8 GB before the fix; this test
 * binary stays near 100 MB, so a peak below the limit shows that no cap was bypassed. */
std::uint64_t
peakRssBytes()
{
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<std::uint64_t>(usage.ru_maxrss) * 1024; // Linux reports kilobytes
}

constexpr std::uint64_t kPeakRssLimitBytes = std::uint64_t{768} << 20;

struct ReproducerSource
{
  const char* name;
  const char* dir;
};

void
PrintTo(const ReproducerSource& source, std::ostream* stream)
{
  *stream << source.name << " (" << source.dir << ")";
}

/** Where the reproducers are read from: the repository's copy, and the shared folder they came from. */
class ReliabilityTest : public ::testing::TestWithParam<ReproducerSource>
{
protected:
  void SetUp() override
  {
    dir_ = GetParam().dir;
    if (!fs::is_directory(dir_))
      GTEST_SKIP() << "no reproducer folder " << dir_ << " (a clone of the repository alone has only test/data)";
    scratch_ = fs::temp_directory_path() /
               ("pcl_cad_tracking_" + std::to_string(::getpid()) + "_reliability_" + GetParam().name + "_" +
                ::testing::UnitTest::GetInstance()->current_test_info()->name());
    // Parameterized test names hold a '/'.
    std::string scratch = scratch_.string();
    std::replace(scratch.begin() + static_cast<std::ptrdiff_t>(fs::temp_directory_path().string().size()) + 1,
                 scratch.end(), '/', '_');
    scratch_ = scratch;
    fs::remove_all(scratch_);
    fs::create_directories(scratch_);
  }

  void TearDown() override
  {
    if (!scratch_.empty())
      fs::remove_all(scratch_);
  }

  /** A reproducer of the folder. */
  std::string file(const std::string& name) const
  {
    return (dir_ / name).string();
  }

  /** The reproducer if the folder has it (the shared one holds the large ones), else `text` written to a scratch
   * file of that name. */
  std::string fileOrGenerated(const std::string& name, const std::string& text) const
  {
    if (fs::is_regular_file(dir_ / name))
      return file(name);
    const std::string path = (scratch_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  std::string scratch(const std::string& name) const
  {
    return (scratch_ / name).string();
  }

  fs::path dir_;
  fs::path scratch_;
};

/** Expects an InputError naming `path` (test_support.h) whose message holds each of `phrases`. */
void
expectRefused(const std::function<void()>& load, const std::string& path, const std::vector<std::string>& phrases)
{
  const InputError error = expectInputError(load, path);
  for (const std::string& phrase : phrases)
    EXPECT_TRUE(contains(error, phrase)) << "missing '" << phrase << "' in: " << error.what();
}

// ---------------------------------------------------------------------------------------------------------------
// CAD models: ids beyond the points (crashes in appendTriangles and VTK), VTK reader crashes, absurd counts.

TEST_P(ReliabilityTest, PlyFaceIndexBeyondTheVerticesIsRefusedWithItsLine)
{
  const std::string path = file("ply_ascii_index_out_of_range.ply");
  expectRefused([&] { loadCadModel(path); }, path, {":13:", "'face' element 1 uses vertex 7", "has 3 vertices"});
}

TEST_P(ReliabilityTest, ObjFaceIndexBeyondTheVerticesIsRefusedWithItsLine)
{
  const std::string path = file("obj_face_index_out_of_range.obj");
  expectRefused([&] { loadCadModel(path); }, path,
                {":4:", "vertex index 99999999 is out of range", "defines 3 vertices"});
}

TEST_P(ReliabilityTest, VrmlCoordIndexBeyondThePointsIsRefused)
{
  const std::string path = file("wrl_coordindex_out_of_range.wrl");
  expectRefused([&] { loadCadModel(path); }, path, {"shape 1", "uses point id 99999", "there are 3 points"});
}

TEST_P(ReliabilityTest, PlyWithoutFinalLineEndLoads)
{
  // Valid apart from the missing line end, on which VTK's reader crashed: now read with the line end added.
  const TriangleMesh mesh = loadCadModel(file("ply_ascii_no_final_newline.ply"));
  EXPECT_EQ(mesh.triangles.size(), 1u);
  EXPECT_EQ(mesh.vertices_model_m.size(), 3u);
}

TEST_P(ReliabilityTest, BinaryPlyWithCorruptFacePropertyIsRefused)
{
  const std::string path = file("ply_binary_flip_abort.ply");
  expectRefused([&] { loadCadModel(path); }, path, {"'face' element has no 'vertex_indices' list"});
}

TEST_P(ReliabilityTest, LegacyVtkPolygonIndexBeyondThePointsIsRefusedWithItsLine)
{
  const std::string path = file("vtk_polygon_index_out_of_range.vtk");
  expectRefused([&] { loadCadModel(path); }, path, {":8:", "POLYGONS cell 1 uses point id 99999", "has 3 points"});
}

TEST_P(ReliabilityTest, VtpConnectivityBeyondThePointsIsRefused)
{
  const std::string path = file("vtp_mutated_segv.vtp");
  expectRefused([&] { loadCadModel(path); }, path, {"polygon", "uses point id 100000", "there are 8 points"});
}

TEST_P(ReliabilityTest, LegacyVtkWithAbsurdCellCountIsRefusedBeforeAllocating)
{
  const std::string path = file("vtk_polygons_1e9_3.8GB.vtk");
  expectRefused([&] { loadCadModel(path); }, path,
                {":7:", "POLYGONS announces 1000000000 cells", "max_cad_model_cells"});
  EXPECT_LT(peakRssBytes(), kPeakRssLimitBytes);
}

TEST_P(ReliabilityTest, CaoCoordinateBeyondFloatRangeIsRefusedWithItsLine)
{
  const std::string path = file("cao_coords_beyond_float.cao");
  expectRefused([&] { loadCadModel(path); }, path, {":4:", "'1e39'", "beyond float range"});
}

TEST_P(ReliabilityTest, CaoIncludeDiamondStopsAtTheFileLoadCap)
{
  // 30 files, each loading the next twice: 2^30 parses before, now stopped after max_cao_file_loads. The error
  // names the file whose load() went over the cap.
  for (const char* top : {"cao_include_diamond/dia0.cao", "cao_include_diamond/dia8.cao"}) {
    try {
      loadCadModel(file(top));
      ADD_FAILURE() << "no InputError for " << top;
    } catch (const InputError& error) {
      EXPECT_EQ(fs::path(error.path()).lexically_normal().parent_path(),
                fs::path(file(top)).lexically_normal().parent_path())
          << error.what();
      EXPECT_GT(error.line(), 0) << error.what();
      EXPECT_TRUE(contains(error, "max_cao_file_loads")) << error.what();
      EXPECT_TRUE(contains(error, "load(\"dia")) << error.what();
    }
  }
  EXPECT_LT(peakRssBytes(), kPeakRssLimitBytes);
}

TEST_P(ReliabilityTest, LegacyVtkHeaderEndingWithoutLineEndIsRefusedAtItsLastLine)
{
  // Found by the independent re-probe (issue 30): a header line that is the file's last, with no line end, made
  // std::out_of_range escape loadCadModel() ("basic_string::substr: __pos (which is 23) > this->size() (which is
  // 22)", no file named). Now the line the header lacks, at the last line there is.
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"vtk_header_only_22b.vtk", {":1:", "the file ends after line 1, before the title line"}},
      {"vtk_title_no_newline.vtk", {":2:", "the file ends after line 2, before the line ASCII or BINARY"}},
      {"vtk_dataset_line_no_newline.vtk", {":4:", "the file ends on its DATASET line"}}};
  for (const auto& [name, phrases] : cases) {
    if (!fs::is_regular_file(file(name)))
      GTEST_SKIP() << "this folder predates the reproducer " << name;
    const std::string path = file(name);
    const auto start = std::chrono::steady_clock::now();
    expectRefused([&] { loadCadModel(path); }, path, phrases);
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 1.0) << path;
  }
}

// Reproducers of the first fuzzing run (fuzz/findings): refused by our checks before VTK or PCL sees them. They
// live in the repository's folder only; the shared one may predate them.

TEST_P(ReliabilityTest, PlyWithoutVertexElementIsRefused)
{
  if (!fs::is_regular_file(file("ply_no_vertex_element_segv.ply")))
    GTEST_SKIP() << "this folder predates the reproducer ply_no_vertex_element_segv.ply";
  const std::string path = file("ply_no_vertex_element_segv.ply");
  expectRefused([&] { loadCadModel(path); }, path, {"no 'vertex' element"});
}

TEST_P(ReliabilityTest, PlyListPropertyWithThreeWordsIsRefusedWithItsLine)
{
  // Found by the 10-minute fuzzing run: "property list uchar" has the word count of a scalar property, and the
  // header check read the list's value type and name past the end of the line (SEGV under ASan).
  if (!fs::is_regular_file(file("ply_list_property_three_words_segv.ply")))
    GTEST_SKIP() << "this folder predates the reproducer ply_list_property_three_words_segv.ply";
  const std::string path = file("ply_list_property_three_words_segv.ply");
  expectRefused([&] { loadCadModel(path); }, path, {":8:", "PLY list property needs", "'property list uchar'"});
}

TEST_P(ReliabilityTest, ObjFaceVertexWithTrailingSlashIsRefusedWithItsLine)
{
  if (!fs::is_regular_file(file("obj_face_trailing_slash_segv.obj")))
    GTEST_SKIP() << "this folder predates the reproducer obj_face_trailing_slash_segv.obj";
  const std::string path = file("obj_face_trailing_slash_segv.obj");
  expectRefused([&] { loadCadModel(path); }, path, {":4:", "'2/'", "empty index after its last '/'"});
}

TEST_P(ReliabilityTest, StlStartingWithSolidThatVtkReadsAsBinaryIsRefusedBeforeAllocating)
{
  if (!fs::is_regular_file(file("stl_solid_with_binary_bytes_oom.stl")))
    GTEST_SKIP() << "this folder predates the reproducer stl_solid_with_binary_bytes_oom.stl";
  // VTK's reader took it for binary and trusted the count at bytes 80..83 (2019914866 triangles). STL is read by the
  // library itself now (model/stl_reader.h): not the exact size of a binary STL, so ASCII, which it is not.
  const std::string path = file("stl_solid_with_binary_bytes_oom.stl");
  expectRefused([&] { loadCadModel(path); }, path, {":6:", "ASCII STL: expected 'vertex'"});
}

TEST_P(ReliabilityTest, StlFilesVtkReadAsBinaryByItsOwnRuleAreReadAsTheAsciiTheyClaimToBe)
{
  // Found by the 10-minute fuzzing run against VTK's reader, which guessed binary from their first bytes (form
  // feeds; a mangled 'vertex') and allocated from the count at bytes 80..83: > 1 GB, > 5 s. Now one error each.
  for (const auto& [name, phrases] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"stl_form_feeds_vtk_reads_as_binary_oom.stl", {":2:", "expected 'facet' or 'endsolid', got 'face_cut'"}},
           {"stl_garbled_ascii_vtk_allocates_timeout.stl", {":5:", "expected 'vertex', got 'veormAAAA'"}}}) {
    if (!fs::is_regular_file(file(name)))
      GTEST_SKIP() << "this folder predates the reproducer " << name;
    const std::string path = file(name);
    expectRefused([&] { loadCadModel(path); }, path, phrases);
  }
}

TEST_P(ReliabilityTest, LegacyVtkMalformedPointValueIsRefusedWithItsLine)
{
  if (!fs::is_regular_file(file("vtk_points_swallow_polygons_oom.vtk")))
    GTEST_SKIP() << "this folder predates the reproducer vtk_points_swallow_polygons_oom.vtk";
  const std::string path = file("vtk_points_swallow_polygons_oom.vtk");
  expectRefused([&] { loadCadModel(path); }, path, {":6:", "'0-0'", "POINTS) is not a number"});
  EXPECT_LT(peakRssBytes(), kPeakRssLimitBytes);
}

TEST_P(ReliabilityTest, LegacyVtkOffsetsLayoutBeforeVersion5IsRefused)
{
  if (!fs::is_regular_file(file("vtk_offsets_layout_in_version_2_segv.vtk")))
    GTEST_SKIP() << "this folder predates the reproducer vtk_offsets_layout_in_version_2_segv.vtk";
  const std::string path = file("vtk_offsets_layout_in_version_2_segv.vtk");
  expectRefused([&] { loadCadModel(path); }, path,
                {":7:", "TRIANGLE_STRIPS in the OFFSETS / CONNECTIVITY layout", "2.1", "from version 5.0"});
}

TEST_P(ReliabilityTest, LegacyVtkBinaryWithMalformedDatasetLineIsRefused)
{
  if (!fs::is_regular_file(file("vtk_binary_dataset_token_segv.vtk")))
    GTEST_SKIP() << "this folder predates the reproducer vtk_binary_dataset_token_segv.vtk";
  const std::string path = file("vtk_binary_dataset_token_segv.vtk");
  expectRefused([&] { loadCadModel(path); }, path, {":4:", "malformed DATASET line"});
}

TEST_P(ReliabilityTest, VrmlMalformedNumberInPointListIsRefusedWithItsLine)
{
  if (!fs::is_regular_file(file("wrl_malformed_point_list_strtod_segv.wrl")))
    GTEST_SKIP() << "this folder predates the reproducer wrl_malformed_point_list_strtod_segv.wrl";
  const std::string path = file("wrl_malformed_point_list_strtod_segv.wrl");
  expectRefused([&] { loadCadModel(path); }, path, {":13:", "'0.0000.0'", "list of 'point' is not a number"});
}

TEST_P(ReliabilityTest, PcdWithBlankHeaderLineIsRefusedWithItsLine)
{
  if (!fs::is_regular_file(file("pcd_blank_first_line_segv.pcd")))
    GTEST_SKIP() << "this folder predates the reproducer pcd_blank_first_line_segv.pcd";
  const std::string path = file("pcd_blank_first_line_segv.pcd");
  expectRefused([&] { loadOrganizedPcd(path); }, path, {":1:", "blank or whitespace-only line"});
}

// ---------------------------------------------------------------------------------------------------------------
// Depth frames: PCL reading out of bounds or allocating from the header, PNG allocating from IHDR, directories.

TEST_P(ReliabilityTest, CompressedPcdWhoseSizesDisagreeIsRefused)
{
  const std::string path = file("pcd_binary_compressed_header_32768x2.pcd");
  expectRefused([&] { loadOrganizedPcd(path); }, path,
                {"786432 bytes uncompressed", "compressed data says it holds 144"});
}

TEST_P(ReliabilityTest, PcdWithCorruptCountIsRefusedWithItsLine)
{
  const std::string path = file("pcd_binary_mutated_segv.pcd");
  expectRefused([&] { loadOrganizedPcd(path); }, path, {":6:", "field count", "max_pcd_field_count"});
}

TEST_P(ReliabilityTest, PcdHeadersClaimingTenThousandSquaredPointsAreRefusedBeforeAllocating)
{
  for (const char* name : {"pcd_header_10000x10000_ascii.pcd", "pcd_header_10000x10000_binary.pcd"}) {
    const std::string path = file(name);
    expectRefused([&] { loadOrganizedPcd(path); }, path, {"10000 x 10000", "max_depth_image_pixels"});
  }
  EXPECT_LT(peakRssBytes(), kPeakRssLimitBytes);
}

TEST_P(ReliabilityTest, PngIhdrClaimingGigapixelsIsRefusedBeforeAllocating)
{
  const std::string path = file("png_ihdr_32768x32768_2GiB.png");
  expectRefused([&] { loadDepthPng(path, 1000.0); }, path, {"32768 x 32768", "max_depth_image_pixels"});
  EXPECT_LT(peakRssBytes(), kPeakRssLimitBytes);
}

TEST_P(ReliabilityTest, DirectoriesNamedLikeFramesAreRefused)
{
  // Before: the .pcd never returned, the .png threw std::bad_alloc, the .bin read as 2^63 - 1 bytes.
  for (const char* name : {"a_directory.pcd", "a_directory.png", "a_directory.bin"}) {
    const std::string path = file(std::string("dir_as_frame/") + name);
    expectRefused([&] { loadDepthFrame(path, 1000.0); }, path, {"is a directory"});
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Calibration files: deep XML (stack overflow in rapidxml), many YAML keys (quadratic duplicate check), deep YAML.

TEST_P(ReliabilityTest, DeeplyNestedXmlIsRefusedBeforeParsing)
{
  std::string text = "<root>";
  for (int i = 0; i < 50000; ++i)
    text += "<a>";
  const std::string path = fileOrGenerated("xml_nest_50000.xml", text);
  expectRefused([&] { loadVispCameraXml(path); }, path, {":1:", "XML nested deeper than 256 elements"});
}

TEST_P(ReliabilityTest, YamlWithSixtyThousandKeysIsCheckedQuickly)
{
  std::string text;
  for (int i = 0; i < 60000; ++i)
    text += "k" + std::to_string(i) + ": 1\n";
  const std::string path = fileOrGenerated("yaml_60000_keys_hang.yaml", text);
  expectRefused([&] { loadRosCameraInfoYaml(path); }, path, {"missing key 'image_width'"});
  // The duplicate check must still find a repeat among them, at its line.
  const std::string duplicate = scratch("duplicate_among_60000.yaml");
  std::ofstream(duplicate) << text << "k17: 2\n";
  expectRefused([&] { loadRosCameraInfoYaml(duplicate); }, duplicate, {":60001:", "duplicate key 'k17'"});
}

TEST_P(ReliabilityTest, DeeplyNestedYamlIsRefused)
{
  // 1400 levels of block mappings fit in max_calibration_file_bytes; yaml-cpp's depth guard stops them.
  std::string text;
  for (int i = 0; i < 1400; ++i)
    text += std::string(static_cast<std::size_t>(i), ' ') + "k:\n";
  const std::string path = scratch("nested_1400.yaml");
  std::ofstream(path) << text;
  ASSERT_LE(fs::file_size(path), max_calibration_file_bytes);
  expectRefused([&] { loadRosCameraInfoYaml(path); }, path, {"nested too deeply"});
  const std::string flow = scratch("flow_100000.yaml");
  std::ofstream(flow) << "a: " << std::string(100000, '[') << std::string(100000, ']') << "\n";
  expectRefused([&] { loadRosCameraInfoYaml(flow); }, flow, {"nested too deeply"});
}

TEST_P(ReliabilityTest, LegacyVtkVersionThatVtkReadsAsZeroGetsTheLegacyLayoutCheck)
{
  // Found by the 10-minute fuzzing run: "Version 5.d" does not match VTK's "%d.%d", so VTK takes version 0.0 and
  // reads the file's OFFSETS sections in the legacy layout (SEGV in vtkDataReader::ReadString).
  if (!fs::is_regular_file(file("vtk_version_5_d_offsets_read_as_legacy_segv.vtk")))
    GTEST_SKIP() << "this folder predates the reproducer vtk_version_5_d_offsets_read_as_legacy_segv.vtk";
  const std::string path = file("vtk_version_5_d_offsets_read_as_legacy_segv.vtk");
  expectRefused([&] { loadCadModel(path); }, path, {":7:", "OFFSETS / CONNECTIVITY layout", "'5.d'"});
}

TEST_P(ReliabilityTest, VrmlPointListThatIsNotWholeTriplesIsRefusedWithItsLine)
{
  // Found by the 10-minute fuzzing run: four numbers on one line of a Coordinate's point list (26 in all); VTK's
  // VRML parser then called strtod on a null pointer (SEGV).
  if (!fs::is_regular_file(file("wrl_point_list_26_numbers_strtod_segv.wrl")))
    GTEST_SKIP() << "this folder predates the reproducer wrl_point_list_26_numbers_strtod_segv.wrl";
  const std::string path = file("wrl_point_list_26_numbers_strtod_segv.wrl");
  expectRefused([&] { loadCadModel(path); }, path,
                {":12:", "the list of 'point' holds 26 numbers, not a whole number of 3D entries"});
}

TEST_P(ReliabilityTest, PcdWhoseAsciiBodyPclReadsShortIsRefusedBeforeConversion)
{
  // Found by the 10-minute fuzzing run: "COUNT 1 01 1" over garbled ASCII lines; PCL's reader returned 144 bytes for
  // 4 x 3 points of 28 bytes and fromPCLPointCloud2() copied 336 (heap overflow under ASan).
  if (!fs::is_regular_file(file("pcd_ascii_count_01_short_body_heap_overflow.pcd")))
    GTEST_SKIP() << "this folder predates the reproducer pcd_ascii_count_01_short_body_heap_overflow.pcd";
  const std::string path = file("pcd_ascii_count_01_short_body_heap_overflow.pcd");
  // Read by the library's own PCD reader now (PCL's corrupted its heap on another body, below): the short line is
  // refused where it is.
  expectRefused([&] { loadOrganizedPcd(path); }, path,
                {":12:", "malformed PCD data: a point of 2 values, not the 3 the FIELDS and COUNT lines announce"});
}

TEST_P(ReliabilityTest, ParsersOfOtherProjectsThatCrashOnAFileEndAsAnInputErrorNotAProcessCrash)
{
  // Found by rerunning the 10-minute fuzzing after the fixes above: files our checks pass on which VTK's PLY reader
  // and VTK's VRML importer crash in their own code. They read in a child process; its death by a signal (Release) or
  // its sanitizer report and exit (ASan builds) is this process's InputError.
  // The PLY file frees a bad pointer: ASan reports it, a Release build's allocator may not notice, and VTK then
  // returns no triangles; either way an InputError. The other two crash in both builds.
  struct Crasher
  {
    std::string name;
    std::function<void(const std::string&)> load;
    std::vector<std::string> phrases;
  };
  const std::vector<Crasher> crashers = {
      {"ply_vtk_ply_close_frees_bad_pointer.ply", [](const std::string& p) { loadCadModel(p); }, {}},
      {"wrl_number_before_index_list_vtk_null_segv.wrl", [](const std::string& p) { loadCadModel(p); },
       {"VTK's VRML importer", "the file is malformed"}},
  };
  for (const Crasher& crasher : crashers) {
    if (!fs::is_regular_file(file(crasher.name)))
      continue; // ../shared/reliability predates these reproducers
    const std::string path = file(crasher.name);
    expectRefused([&] { crasher.load(path); }, path, crasher.phrases);
  }
  // The same readers still read good files through the child: the mesh comes back whole.
  const TriangleMesh cube = loadCadModel(PCL_CAD_TRACKING_TEST_DATA_DIR "/models/unit_cube.ply");
  EXPECT_EQ(cube.numTriangles(), 12u);
}

TEST_P(ReliabilityTest, PcdBodyOnWhichPclCorruptedItsHeapIsReadByTheLibrarysOwnReader)
{
  // Found by the same rerun: a binary body after a header with COUNT 2 for x, which PCL 1.13's PCDReader::read
  // answered by corrupting its own heap (a 100 TB std::string length when it listed the fields). The header is
  // consistent and the body long enough, so the library's own reader (depth_frame_io.cpp) reads its z values.
  if (!fs::is_regular_file(file("pcd_binary_body_pcl_overwrites_heap.pcd")))
    GTEST_SKIP() << "this folder predates the reproducer pcd_binary_body_pcl_overwrites_heap.pcd";
  const DepthFrame odd = loadOrganizedPcd(file("pcd_binary_body_pcl_overwrites_heap.pcd"));
  EXPECT_EQ(odd.width, 4);
  EXPECT_EQ(odd.height, 3);

  // A frame written by PCL's writer comes back exactly, NaN where there was no depth.
  DepthFrame frame(5, 4);
  for (std::size_t i = 0; i < frame.depth_m.size(); ++i)
    frame.depth_m[i] = i % 3 == 0 ? std::nanf("") : 0.5f + 0.125f * static_cast<float>(i);
  CameraIntrinsics intrinsics;
  intrinsics.width = 5;
  intrinsics.height = 4;
  intrinsics.fx = intrinsics.fy = 4.0;
  intrinsics.cx = 2.0;
  intrinsics.cy = 1.5;
  const std::string pcd = scratch("frame.pcd");
  saveOrganizedPcd(pcd, frame, intrinsics);
  const DepthFrame loaded = loadOrganizedPcd(pcd);
  ASSERT_EQ(loaded.depth_m.size(), frame.depth_m.size());
  for (std::size_t i = 0; i < frame.depth_m.size(); ++i)
    EXPECT_TRUE(std::isnan(frame.depth_m[i]) ? std::isnan(loaded.depth_m[i])
                                             : std::abs(loaded.depth_m[i] - frame.depth_m[i]) < 1e-6f)
        << i;
}

TEST_P(ReliabilityTest, MalformedFlowMappingThatLoopsYamlCppIsRefusedAtItsLine)
{
  // Found by fuzz_intrinsics_json: an unclosed quote inside a flow mapping (line 4). yaml-cpp 0.7's LoadAll looped on
  // it for ever, a document per turn (> 35 s, > 2.3 GB); the same text named .yaml did the same.
  if (!fs::is_regular_file(file("json_malformed_flow_yaml_cpp_slow.json")))
    GTEST_SKIP() << "this folder predates the reproducer json_malformed_flow_yaml_cpp_slow.json";
  const std::string path = file("json_malformed_flow_yaml_cpp_slow.json");
  expectRefused([&] { loadCameraIntrinsics(path); }, path, {":4:", "malformed JSON", "cannot be parsed past"});
  const std::string as_yaml = scratch("malformed_flow.yaml");
  fs::copy_file(path, as_yaml);
  expectRefused([&] { loadRosCameraInfoYaml(as_yaml); }, as_yaml, {":4:", "malformed YAML", "cannot be parsed past"});
  // A real second document (after "---") is still told apart, at its line.
  const std::string two = scratch("two_documents.yaml");
  std::ofstream(two) << "image_width: 640\n---\nimage_width: 320\n";
  expectRefused([&] { loadRosCameraInfoYaml(two); }, two, {":2:", "a second YAML document is not supported"});
}

// ---------------------------------------------------------------------------------------------------------------
// Tracking faults: an unreadable frame of a sequence is one flagged frame.

TEST_P(ReliabilityTest, DirectoryInPlaceOfATumFrameIsAFlaggedFrame)
{
  const std::string folder = file("tum_with_directory_frame");
  TumSequenceOptions options;
  options.intrinsics.intrinsics = tumDefaultIntrinsics();
  const std::unique_ptr<DepthSequence> sequence = openTumSequence(folder, options);
  ASSERT_EQ(sequence->size(), 3);
  const std::string directory_frame = folder + "/depth/adir.png";
  expectRefused([&] { sequence->frame(1); }, directory_frame, {"is a directory"});

  const TriangleMesh box = makeBoxMesh(Eigen::Vector3d::Constant(-0.1), Eigen::Vector3d::Constant(0.1));
  CadModelTracker tracker(box, sequence->intrinsics(), test::softwareRendering());
  DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
  renderer.setIntrinsics(sequence->intrinsics());
  renderer.setModel(box);
  const TrackingEvaluation evaluation =
      evaluateTracking(*sequence, tracker, renderer, *sequence->initialCameraFromModel());
  ASSERT_EQ(evaluation.frames.size(), 3u); // the run went on past the bad frame
  EXPECT_NE(std::find(evaluation.failed_frames.begin(), evaluation.failed_frames.end(), 1),
            evaluation.failed_frames.end());
  EXPECT_TRUE(evaluation.frames[1].failure.find("adir.png: is a directory") != std::string::npos)
      << evaluation.frames[1].failure;
}

INSTANTIATE_TEST_SUITE_P(Reproducers, ReliabilityTest,
                         ::testing::Values(ReproducerSource{"repository",
                                                            PCL_CAD_TRACKING_TEST_DATA_DIR "/reliability"},
                                           ReproducerSource{"shared", PCL_CAD_TRACKING_SHARED_RELIABILITY_DIR}),
                         [](const ::testing::TestParamInfo<ReproducerSource>& info) { return info.param.name; });

// ---------------------------------------------------------------------------------------------------------------
// Cases beside the reproducers: the same checks on inputs generated here.

class ReliabilityScratchTest : public test::ScratchDirectoryTest
{
};

TEST_F(ReliabilityScratchTest, DevicesAreRefusedByEveryDepthReader)
{
  // /dev/zero never ends; it used to read as an empty file.
  expectRefused([] { loadDepthPng("/dev/zero", 1000.0); }, "/dev/zero", {"not a regular file"});
  expectRefused([] { loadVispDepthBin("/dev/zero", 0.001); }, "/dev/zero", {"not a regular file"});
  expectRefused([] { loadOrganizedPcd("/dev/zero"); }, "/dev/zero", {"not a regular file"});
}

/** A PNG chunk with its length and CRC. */
void
appendChunk(std::string& png, const std::string& type, const std::string& data)
{
  const auto appendUint32 = [&png](std::uint32_t value) {
    for (int shift = 24; shift >= 0; shift -= 8)
      png.push_back(static_cast<char>((value >> shift) & 0xFF));
  };
  appendUint32(static_cast<std::uint32_t>(data.size()));
  const std::string type_and_data = type + data;
  png += type_and_data;
  appendUint32(static_cast<std::uint32_t>(
      crc32(0, reinterpret_cast<const Bytef*>(type_and_data.data()), static_cast<uInt>(type_and_data.size()))));
}

TEST_F(ReliabilityScratchTest, PngTooSmallForItsIhdrIsRefusedBeforeAllocating)
{
  // 8192 x 4096 is within the pixel cap (64 MiB of samples), but 100 bytes cannot hold it at any deflate ratio.
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  for (const std::uint32_t value : {8192u, 4096u})
    for (int shift = 24; shift >= 0; shift -= 8)
      ihdr.push_back(static_cast<char>((value >> shift) & 0xFF));
  ihdr += std::string("\x10\x00\x00\x00\x00", 5); // 16-bit, grayscale, deflate, adaptive filter, no interlace
  appendChunk(png, "IHDR", ihdr);
  appendChunk(png, "IDAT", std::string("\x78\x9c\x03\x00\x00\x00\x00\x01", 8));
  appendChunk(png, "IEND", "");
  const std::string path = write("small_for_ihdr.png", png);
  expectRefused([&] { loadDepthPng(path, 1000.0); }, path, {"8192 x 4096", "deflate's largest compression ratio"});
  EXPECT_LT(peakRssBytes(), kPeakRssLimitBytes);
}

TEST_F(ReliabilityScratchTest, PcdBodiesShorterThanTheirHeaderAreRefused)
{
  const std::string header = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 640\n"
                             "HEIGHT 480\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 307200\n";
  const std::string binary = write("short_binary.pcd", header + "DATA binary\n" + std::string(12, '\0'));
  expectRefused([&] { loadOrganizedPcd(binary); }, binary, {"truncated PCD", "3686400 bytes of binary data"});
  const std::string ascii = write("short_ascii.pcd", header + "DATA ascii\n0 0 1\n");
  expectRefused([&] { loadOrganizedPcd(ascii); }, ascii, {"truncated PCD", "ASCII data"});
  const std::string mismatch =
      write("points_mismatch.pcd", "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\n"
                                   "HEIGHT 2\nPOINTS 5\nDATA ascii\n0 0 1\n0 0 1\n0 0 1\n0 0 1\n");
  expectRefused([&] { loadOrganizedPcd(mismatch); }, mismatch, {"POINTS says 5"});
}

TEST_F(ReliabilityScratchTest, NegativeAndTextureIndicesOfObjAreChecked)
{
  const std::string vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const TriangleMesh relative = loadCadModel(write("relative.obj", vertices + "f -3 -2 -1\n"));
  EXPECT_EQ(relative.triangles.size(), 1u);
  const std::string before_first = write("before_first.obj", vertices + "f -4 -2 -1\n");
  expectRefused([&] { loadCadModel(before_first); }, before_first, {":4:", "vertex index -4 is out of range"});
  const std::string texture = write("texture.obj", vertices + "vt 0 0\nf 1/1 2/2 3/1\n");
  expectRefused([&] { loadCadModel(texture); }, texture, {":5:", "texture coordinate index 2 is out of range"});
}

TEST_F(ReliabilityScratchTest, ObjFaceVerticesWithEmptyOrMissingIndicesAreRefused)
{
  const std::string vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  for (const char* face : {"f 1 2// 3\n", "f 1 2/1/1/ 3\n", "f 1/1/1/1 2 3\n"}) {
    const std::string path = write("slash.obj", vertices + "vt 0 0\nvn 0 0 1\n" + face);
    expectRefused([&] { loadCadModel(path); }, path, {":6:", "empty index after its last '/' or too many slashes"});
  }
  const std::string no_vt = write("no_vt.obj", vertices + "f 1/1 2/1 3/1\n");
  expectRefused([&] { loadCadModel(no_vt); }, no_vt, {":4:", "texture coordinate index 1 is out of range"});
  const std::string no_vn = write("no_vn.obj", vertices + "f 1//1 2//1 3//1\n");
  expectRefused([&] { loadCadModel(no_vn); }, no_vn, {":4:", "normal index 1 is out of range"});
  const TriangleMesh with_normals = loadCadModel(write("normals.obj", vertices + "vn 0 0 1\nf 1//1 2//1 3//1\n"));
  EXPECT_EQ(with_normals.triangles.size(), 1u);
}

TEST_F(ReliabilityScratchTest, LegacyVtkOffsetsLayoutLoadsFromVersion5)
{
  const std::string body = "ASCII\nDATASET POLYDATA\nPOINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 2 3\n"
                           "OFFSETS vtktypeint64\n0 3\nCONNECTIVITY vtktypeint64\n0 1 2\n";
  const TriangleMesh mesh = loadCadModel(write("v51.vtk", "# vtk DataFile Version 5.1\nt\n" + body));
  EXPECT_EQ(mesh.triangles.size(), 1u);
  const std::string old = write("v42.vtk", "# vtk DataFile Version 4.2\nt\n" + body);
  expectRefused([&] { loadCadModel(old); }, old, {":7:", "POLYGONS in the OFFSETS / CONNECTIVITY layout", "4.2"});
  const std::string glued = write("glued.vtk", "# vtk DataFile Version 3.0\nt\nASCII\nDATASET POLYDATA x\n");
  expectRefused([&] { loadCadModel(glued); }, glued, {":4:", "malformed DATASET line"});
}

TEST_F(ReliabilityScratchTest, VrmlListsHoldOnlyNumbers)
{
  const std::string head = "#VRML V2.0 utf8\nShape { geometry IndexedFaceSet {\n";
  const std::string good = write("good.wrl", head + "coord Coordinate { point [ 0 0 0, 1.0 0 0, 0 1 -0.0 ] }\n"
                                                    "coordIndex [ 0, 1, 2, -1 ] } }\n");
  EXPECT_EQ(loadCadModel(good).triangles.size(), 1u);
  const std::string bad_index = write("bad_index.wrl", head + "coord Coordinate { point [ 0 0 0, 1 0 0, 0 1 0 ] }\n"
                                                              "coordIndex [ 0, 1.5, 2, -1 ] } }\n");
  expectRefused([&] { loadCadModel(bad_index); }, bad_index, {":4:", "'1.5'", "is not an integer"});
  const std::string high = write("high.wrl", head + "coord Coordinate { \xafpoint [ 0 0 0 ] } } }\n");
  expectRefused([&] { loadCadModel(high); }, high, {":3:", "non-ASCII byte"});
}

TEST_F(ReliabilityScratchTest, PcdHeaderWithWhitespaceLineIsRefused)
{
  const std::string path = write("blank.pcd", "VERSION .7\nFIELDS x y z\n\t\r\nSIZE 4 4 4\nTYPE F F F\n");
  expectRefused([&] { loadOrganizedPcd(path); }, path, {":3:", "blank or whitespace-only line"});
}

TEST_F(ReliabilityScratchTest, PlyWithFacesButNoVerticesIsRefused)
{
  const std::string path = write("no_vertices.ply", "ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\n"
                                                    "property float y\nproperty float z\nelement face 1\n"
                                                    "property list uchar int vertex_indices\nend_header\n3 0 1 2\n");
  expectRefused([&] { loadCadModel(path); }, path, {"announces 1 faces but no vertices"});
}

TEST_F(ReliabilityScratchTest, BinaryPlyFaceIndexIsRefusedWithItsOffset)
{
  std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const std::size_t data_begin = ply.size();
  ply += std::string(36, '\0');
  ply.push_back('\3');
  for (const std::int32_t id : {0, 1, -5})
    ply.append(reinterpret_cast<const char*>(&id), 4);
  const std::string path = write("binary_bad_id.ply", ply);
  expectRefused([&] { loadCadModel(path); }, path,
                {"uses vertex -5", "at byte offset " + std::to_string(data_begin + 36 + 1 + 8)});
}

TEST_F(ReliabilityScratchTest, AsciiPlyElementSplitOverLinesIsRefused)
{
  // VTK's reader takes one element per line; a short line made it read past the values it had.
  const std::string path = write("split.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                                              "property float y\nproperty float z\nend_header\n0 0\n0\n1 0 0\n0 1 0\n");
  expectRefused([&] { loadCadModel(path); }, path, {":8:", "'vertex' element 1 has 2 values"});
}

TEST_F(ReliabilityScratchTest, LegacyVtkCountsBeyondTheDataAreRefused)
{
  const std::string header = "# vtk DataFile Version 3.0\nx\nASCII\nDATASET POLYDATA\n";
  const std::string points = write("points.vtk", header + "POINTS 1000000 float\n0 0 0 1 0 0 0 1 0\n");
  expectRefused([&] { loadCadModel(points); }, points, {":5:", "POINTS announces 3000000 values"});
  const std::string point_data =
      write("point_data.vtk", header + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 1 2\n"
                                       "POINT_DATA 1000000\nSCALARS s float 1\nLOOKUP_TABLE default\n0 0 0\n");
  expectRefused([&] { loadCadModel(point_data); }, point_data,
                {":9:", "POINT_DATA 1000000 does not match the 3 points"});
  const std::string good = write("good.vtk", header + "POINTS 3 float\n0 0 0 1 0 0 0 1 0\nPOLYGONS 1 4\n3 0 1 2\n"
                                                      "POINT_DATA 3\nSCALARS s float 1\nLOOKUP_TABLE default\n0 0 0\n");
  EXPECT_EQ(loadCadModel(good).triangles.size(), 1u);
}

TEST_F(ReliabilityScratchTest, CaoPlacementsThatLeaveFloatRangeAreRefused)
{
  write("part.cao", "V1\n3\n0 0 0\n1 0 0\n0 1 0\n0\n0\n1\n3 0 1 2\n");
  const std::string top = write("top.cao", "V1\nload(\"part.cao\", t=[3e38; 0; 0])\nload(\"part.cao\", t=[3e38; 0; "
                                           "0])\n0\n0\n0\n0\n");
  // Each translation is within float range, but a unit scale of 10 pushes the vertices beyond it.
  expectRefused([&] { loadCadModel(top, 10.0); }, top, {"beyond float range", "after the unit scale"});
}

// ---------------------------------------------------------------------------------------------------------------
// Special files in the place of a text file or a model (issue 30's re-probe): a FIFO blocked pcl_cad_track in open()
// for ever; a link to /dev/zero or a 3 GiB sparse file was read line by line until about 1.1 GB were allocated (16.8
// GB without a limit), then taken for an empty file. Each must now be refused before it is opened: within a second
// and without memory to speak of, in a message naming the file and saying what it is.

/** The process's resident memory, and its peak since the last reset (Linux's VmRSS and VmHWM), in bytes. */
std::uint64_t
procStatusBytes(const char* field)
{
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind(field, 0) == 0)
      return std::stoull(line.substr(std::string(field).size())) * 1024; // "VmHWM:    1234 kB"
  return 0;
}

/** How much a call raised the process's peak resident memory: Linux resets the peak (VmHWM) to the present size
 * when "5" is written to /proc/self/clear_refs, so the peak afterwards less the size before is what the call took
 * at its most. */
class PeakMemoryGrowth
{
public:
  PeakMemoryGrowth()
  {
    std::ofstream("/proc/self/clear_refs") << "5";
    before_bytes_ = procStatusBytes("VmRSS:");
  }
  std::uint64_t bytes() const
  {
    const std::uint64_t peak_bytes = procStatusBytes("VmHWM:");
    return peak_bytes > before_bytes_ ? peak_bytes - before_bytes_ : 0;
  }

private:
  std::uint64_t before_bytes_ = 0;
};

constexpr double kRefusalTimeLimitS = 1.0; // a hang guard: the refusals take well under a millisecond
constexpr std::uint64_t kRefusalMemoryLimitBytes = std::uint64_t{50} << 20;

class SpecialFileTest : public test::ScratchDirectoryTest
{
protected:
  enum class Kind { fifo, link_to_dev_zero, sparse_3_gib };

  /** Makes a special file of `kind` at `name` in the scratch folder. */
  std::string make(Kind kind, const std::string& name) const
  {
    const std::string at = path(name);
    fs::remove(at);
    if (kind == Kind::fifo) {
      EXPECT_EQ(::mkfifo(at.c_str(), 0600), 0) << at;
    } else if (kind == Kind::link_to_dev_zero) {
      fs::create_symlink("/dev/zero", at);
    } else {
      std::ofstream(at, std::ios::binary).put('#');
      fs::resize_file(at, std::uint64_t{3} << 30); // sparse: no disk space taken
    }
    return at;
  }

  /** What the refusal of each kind must say. */
  static std::string phrase(Kind kind)
  {
    switch (kind) {
    case Kind::fifo:
      return "is a FIFO, not a regular file";
    case Kind::link_to_dev_zero:
      return "is a character device (a symbolic link to /dev/zero), not a regular file";
    case Kind::sparse_3_gib:
      return "the file has 3221225472 bytes, more than the";
    }
    return "";
  }

  /** Expects `load` to refuse the special file `at` with an InputError naming it, phrase(kind) and `cap_phrase` (the
   * cap, for the sparse file), within kRefusalTimeLimitS and kRefusalMemoryLimitBytes. Should a reader open a FIFO
   * again, it would block in open() until a writer comes: after the time limit this test opens the FIFO's writing
   * end once, which ends that wait, so that the regression fails the test rather than hanging it. */
  void expectRefusedQuickly(const std::function<void()>& load, const std::string& at, Kind kind,
                            const std::string& cap_phrase = "")
  {
    SCOPED_TRACE(at + ": " + phrase(kind));
    std::vector<std::string> phrases = {phrase(kind)};
    if (kind == Kind::sparse_3_gib && !cap_phrase.empty())
      phrases.push_back(cap_phrase);
    const PeakMemoryGrowth memory;
    const auto start = std::chrono::steady_clock::now();
    std::future<void> refusal = std::async(std::launch::async, [&] { expectRefused(load, at, phrases); });
    if (refusal.wait_for(std::chrono::duration<double>(kRefusalTimeLimitS)) != std::future_status::ready &&
        kind == Kind::fifo) {
      ADD_FAILURE() << "still waiting after " << kRefusalTimeLimitS << " s: the reader opened the FIFO";
      const int writer = ::open(at.c_str(), O_WRONLY | O_NONBLOCK);
      if (writer >= 0)
        ::close(writer);
    }
    refusal.get();
    const double elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(elapsed_s, kRefusalTimeLimitS);
    EXPECT_LT(memory.bytes(), kRefusalMemoryLimitBytes);
    std::printf("%-44s refused in %.3f ms, peak memory +%.1f MB\n", fs::path(at).filename().string().c_str(),
                elapsed_s * 1e3, static_cast<double>(memory.bytes()) / 1e6);
  }

  /** A TUM folder with one frame (its size is read where the intrinsics come from a file). */
  std::string tumFolder() const
  {
    fs::create_directories(path("tum/depth"));
    DepthFrame frame(8, 6);
    std::fill(frame.depth_m.begin(), frame.depth_m.end(), 1.0f);
    saveDepthPng(path("tum/depth/0.png"), frame, 5000.0);
    std::ofstream(path("tum/depth.txt")) << "# timestamp filename\n1305031102.175304 depth/0.png\n";
    return path("tum");
  }

  static constexpr Kind kinds[] = {Kind::fifo, Kind::link_to_dev_zero, Kind::sparse_3_gib};
};

TEST_F(SpecialFileTest, PoseFilesAreRefusedBeforeOpening)
{
  for (const Kind kind : kinds) {
    const std::string pose = make(kind, "pose.txt");
    expectRefusedQuickly([&] { loadPoseMatrixText(pose); }, pose, kind, "1 MiB (max_pose_file_bytes)");
  }
}

TEST_F(SpecialFileTest, TumGroundTruthAndDepthListsAreRefusedBeforeOpening)
{
  TumSequenceOptions options;
  options.intrinsics.intrinsics = tumDefaultIntrinsics();
  const std::string folder = tumFolder();
  for (const Kind kind : kinds) {
    const std::string ground_truth = make(kind, "tum/groundtruth.txt");
    expectRefusedQuickly([&] { openTumSequence(folder, options); }, ground_truth, kind,
                         "256 MiB (max_tum_list_file_bytes) a ground-truth file may have");
  }
  fs::remove(path("tum/groundtruth.txt"));
  for (const Kind kind : kinds) {
    // Through openDepthSequence(), as pcl_cad_track opens it: a FIFO depth.txt was "missing" before.
    const std::string list = make(kind, "tum/depth.txt");
    expectRefusedQuickly([&] { openDepthSequence(folder); }, list, kind,
                         "256 MiB (max_tum_list_file_bytes) a TUM depth frame list may have");
  }
}

TEST_F(SpecialFileTest, TumCalibrationFileInPlaceIsRefusedNotSkipped)
{
  // A FIFO or a device depth_camera.yaml was skipped without a word (the run then said its files carry no
  // intrinsics).
  const std::string folder = tumFolder();
  for (const Kind kind : kinds) {
    const std::string calibration = make(kind, std::string("tum/") + tumCalibrationFileName());
    expectRefusedQuickly([&] { openTumSequence(folder, TumSequenceOptions()); }, calibration, kind,
                         "1 MiB (max_calibration_file_bytes)");
  }
}

TEST_F(SpecialFileTest, CalibrationModelAndDepthFilesAreRefusedBeforeOpening)
{
  for (const Kind kind : kinds) {
    const std::string yaml = make(kind, "camera.yaml");
    expectRefusedQuickly([&] { loadCameraIntrinsics(yaml); }, yaml, kind, "1 MiB (max_calibration_file_bytes)");
    const std::string xml = make(kind, "camera.xml");
    expectRefusedQuickly([&] { loadVispCameraXml(xml); }, xml, kind, "1 MiB (max_calibration_file_bytes)");
    for (const char* extension : {".ply", ".vtk", ".stl", ".cao"}) {
      const std::string model = make(kind, std::string("model") + extension);
      expectRefusedQuickly([&] { loadCadModel(model); }, model, kind, "1 GiB (max_cad_model_file_bytes)");
    }
    const std::string png = make(kind, "depth.png");
    expectRefusedQuickly([&] { loadDepthPng(png, 1000.0); }, png, kind, "1 GiB (max_depth_file_bytes)");
    expectRefusedQuickly([&] { readDepthImageSize(png); }, png, kind, "1 GiB (max_depth_file_bytes)");
  }
}

TEST_F(ReliabilityScratchTest, ModelReadersOutOfMemoryAreRefusedInWords)
{
  // The re-probe found VTP files refused with "std::bad_alloc" and "vector::_M_default_append" as the reason (the
  // files themselves were not kept). A VTP whose counts are far beyond its data makes VTK's reader allocate from
  // them in the child process, whose address space is limited: the answer must say so in words.
  const std::string vtp = write("huge_counts.vtp", R"(<?xml version="1.0"?>
<VTKFile type="PolyData" version="0.1" byte_order="LittleEndian">
  <PolyData>
    <Piece NumberOfPoints="3" NumberOfPolys="1">
      <Points>
        <DataArray type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0</DataArray>
      </Points>
      <Polys>
        <DataArray type="Int64" Name="connectivity" format="ascii">0 1 2</DataArray>
        <DataArray type="Int64" Name="offsets" format="ascii">3</DataArray>
      </Polys>
    </Piece>
  </PolyData>
</VTKFile>
)");
  // The good file loads; its twin announcing 4e18 points is refused, by our check or by the reader in words.
  EXPECT_EQ(loadCadModel(vtp).triangles.size(), 1u);
  std::ifstream good(vtp);
  std::string text((std::istreambuf_iterator<char>(good)), std::istreambuf_iterator<char>());
  text.replace(text.find("NumberOfPoints=\"3\""), 18, "NumberOfPoints=\"4000000000000000000\"");
  const std::string huge = write("huge_points.vtp", text);
  const InputError error = expectInputError([&] { loadCadModel(huge); }, huge);
  EXPECT_FALSE(contains(error, "std::")) << error.what();
  EXPECT_FALSE(contains(error, "_M_")) << error.what();

  // Whatever check a future file slips past: a reader in the child that runs out of memory, or asks a vector for
  // more than it can hold, answers in words, naming the file and the reader.
  const std::vector<std::function<std::vector<unsigned char>()>> exhausted = {
      []() -> std::vector<unsigned char> { throw std::bad_alloc(); },
      []() -> std::vector<unsigned char> {
        std::vector<unsigned char> bytes;
        bytes.resize(std::numeric_limits<std::size_t>::max()); // std::length_error "vector::_M_default_append"
        return bytes;
      }};
  for (const auto& read : exhausted) {
    const InputError answer = expectInputError([&] { detail::readIsolated(huge, "VTK's XML PolyData reader", read); }, huge);
    EXPECT_TRUE(contains(answer, "VTK's XML PolyData reader")) << answer.what();
    EXPECT_TRUE(contains(answer, "the file declares more data than it holds, or than memory allows")) << answer.what();
    EXPECT_FALSE(contains(answer, "std::")) << answer.what();
    EXPECT_FALSE(contains(answer, "_M_")) << answer.what();
  }
}

// ---------------------------------------------------------------------------------------------------------------
// Tracking faults that live in the trackers.

class TrackerFaultTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    intrinsics_ = tumDefaultIntrinsics();
    box_ = makeBoxMesh(Eigen::Vector3d::Constant(-0.1), Eigen::Vector3d::Constant(0.1));
    pose_.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
    DepthRenderer renderer(DepthRendererBackend::SOFTWARE);
    renderer.setIntrinsics(intrinsics_);
    renderer.setModel(box_);
    renderer.render(pose_, frame_);
  }

  CameraIntrinsics intrinsics_;
  TriangleMesh box_;
  Eigen::Isometry3d pose_ = Eigen::Isometry3d::Identity();
  DepthFrame frame_;
};

TEST_F(TrackerFaultTest, NanPoseFromResetIsAFlaggedFailure)
{
  // Before: CadModelTracker::track threw std::invalid_argument from the renderer; FrameToFrameTracker "tracked"
  // and reported a NaN pose.
  CadModelTracker model_tracker(box_, intrinsics_, test::softwareRendering());
  FrameToFrameTracker frame_tracker(intrinsics_, test::softwareRendering());
  Eigen::Isometry3d nan_pose = pose_;
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  for (DepthTracker* tracker :
       {static_cast<DepthTracker*>(&model_tracker), static_cast<DepthTracker*>(&frame_tracker)}) {
    tracker->reset(nan_pose);
    for (int frame = 0; frame < 2; ++frame) {
      TrackingReport report;
      ASSERT_NO_THROW(report = tracker->track(frame_)) << tracker->method();
      EXPECT_FALSE(report.tracked) << tracker->method();
      EXPECT_NE(report.failure_reason.find("is not finite"), std::string::npos) << report.failure_reason;
    }
    tracker->reset(pose_); // a finite pose tracks again
    EXPECT_TRUE(tracker->track(frame_).tracked) << tracker->method();
  }
}

TEST_F(TrackerFaultTest, FrameWithTooFewValuesSaysHowManyItHolds)
{
  CadModelTracker tracker(box_, intrinsics_, test::softwareRendering());
  tracker.reset(pose_);
  DepthFrame short_frame = frame_;
  short_frame.depth_m.resize(100);
  TrackingReport report;
  ASSERT_NO_THROW(report = tracker.track(short_frame));
  EXPECT_FALSE(report.tracked);
  EXPECT_NE(report.failure_reason.find("holds 100 depth values"), std::string::npos) << report.failure_reason;
  EXPECT_NE(report.failure_reason.find("640 x 480 needs 307200"), std::string::npos) << report.failure_reason;
}

} // namespace
