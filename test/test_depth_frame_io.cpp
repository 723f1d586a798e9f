#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/common/input_error.h>

#include "test_support.h"

#include <gtest/gtest.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <string>
#include <unistd.h>
#include <vector>

using pcl::cad_tracking::CameraIntrinsics;
using pcl::cad_tracking::DepthFrame;
using pcl::cad_tracking::InputError;
using pcl::cad_tracking::PcdPointType;
using pcl::cad_tracking::test::contains;
using pcl::cad_tracking::test::expectInputError;

namespace {

const std::string visp_mbt_dir = std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) + "/mbt-depth";
const std::string castle_simu_depth = visp_mbt_dir + "/Castle-simu/Depth/Depth_0001.bin";
const std::string castel_depth = visp_mbt_dir + "/castel/castel/depth_image_0000.bin";
constexpr double castle_simu_scale_m_per_unit = 0.000030518;
constexpr double castel_scale_m_per_unit = 0.000124986647;
const float nan = std::numeric_limits<float>::quiet_NaN();

using Bytes = std::vector<std::uint8_t>;

Bytes
readBytes(const std::string& path)
{
  std::ifstream file(path, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
}

/** Raw value of pixel (u, v) read straight from the bytes of a ViSP .bin file, independently of the reader. */
unsigned
rawVispValue(const Bytes& bytes, int u, int v)
{
  const std::size_t width = bytes[4] | bytes[5] << 8 | bytes[6] << 16 | static_cast<std::size_t>(bytes[7]) << 24;
  const std::size_t at = 8 + 2 * (static_cast<std::size_t>(v) * width + static_cast<std::size_t>(u));
  return bytes[at] | bytes[at + 1] << 8;
}

// A minimal PNG encoder (uncompressed deflate blocks) so that the reader is checked against files it did not write.

std::uint32_t
crc32(const unsigned char* data, std::size_t size, std::uint32_t crc = 0)
{
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int bit = 0; bit < 8; ++bit)
      crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

void
appendBigEndian32(Bytes& out, std::uint32_t value)
{
  for (int shift = 24; shift >= 0; shift -= 8)
    out.push_back(static_cast<unsigned char>(value >> shift));
}

void
appendChunk(Bytes& png, const char* type, const Bytes& data)
{
  appendBigEndian32(png, static_cast<std::uint32_t>(data.size()));
  Bytes typed(type, type + 4);
  typed.insert(typed.end(), data.begin(), data.end());
  png.insert(png.end(), typed.begin(), typed.end());
  appendBigEndian32(png, crc32(typed.data(), typed.size()));
}

/** `samples` row-major, each stored in `bit_depth` bits (8 or 16), `channels` per pixel. */
Bytes
makePng(std::uint32_t width, std::uint32_t height, int bit_depth, int color_type, int channels,
        const std::vector<unsigned>& samples)
{
  Bytes png = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  Bytes header;
  appendBigEndian32(header, width);
  appendBigEndian32(header, height);
  header.insert(header.end(), {static_cast<unsigned char>(bit_depth), static_cast<unsigned char>(color_type), 0, 0, 0});
  appendChunk(png, "IHDR", header);

  Bytes scanlines;
  std::size_t sample = 0;
  for (std::uint32_t v = 0; v < height; ++v) {
    scanlines.push_back(0); // filter: none
    for (std::uint32_t i = 0; i < width * static_cast<std::uint32_t>(channels); ++i, ++sample) {
      if (bit_depth == 16)
        scanlines.push_back(static_cast<unsigned char>(samples[sample] >> 8));
      scanlines.push_back(static_cast<unsigned char>(samples[sample] & 0xFF));
    }
  }
  Bytes zlib = {0x78, 0x01, 0x01}; // zlib header, then one final stored block
  const auto length = static_cast<std::uint16_t>(scanlines.size());
  zlib.insert(zlib.end(),
              {static_cast<unsigned char>(length & 0xFF), static_cast<unsigned char>(length >> 8),
               static_cast<unsigned char>(~length & 0xFF), static_cast<unsigned char>((~length >> 8) & 0xFF)});
  zlib.insert(zlib.end(), scanlines.begin(), scanlines.end());
  std::uint32_t a = 1;
  std::uint32_t b = 0;
  for (const unsigned char byte : scanlines) {
    a = (a + byte) % 65521;
    b = (b + a) % 65521;
  }
  appendBigEndian32(zlib, b << 16 | a);
  appendChunk(png, "IDAT", zlib);
  appendChunk(png, "IEND", {});
  return png;
}

using DepthFrameIoTest = pcl::cad_tracking::test::ScratchDirectoryTest;

/** A small frame with missing pixels, distinct values everywhere else and an asymmetric layout. */
DepthFrame
makeTestFrame(double step_m)
{
  DepthFrame frame(7, 5);
  for (int v = 0; v < frame.height; ++v)
    for (int u = 0; u < frame.width; ++u)
      frame.at(u, v) = static_cast<float>((1000 + 37 * u + 211 * v) * step_m);
  frame.at(0, 0) = nan;
  frame.at(6, 1) = nan;
  frame.at(3, 4) = nan;
  return frame;
}

void
expectSameMissing(const DepthFrame& expected, const DepthFrame& actual)
{
  ASSERT_EQ(actual.width, expected.width);
  ASSERT_EQ(actual.height, expected.height);
  for (std::size_t i = 0; i < expected.depth_m.size(); ++i)
    EXPECT_EQ(std::isnan(actual.depth_m[i]), std::isnan(expected.depth_m[i])) << "pixel " << i;
}

void
depthRange(const DepthFrame& frame, float& min_m, float& max_m)
{
  min_m = std::numeric_limits<float>::infinity();
  max_m = -min_m;
  for (const float depth : frame.depth_m)
    if (std::isfinite(depth)) {
      min_m = std::min(min_m, depth);
      max_m = std::max(max_m, depth);
    }
}

CameraIntrinsics
intrinsicsFor(const DepthFrame& frame)
{
  CameraIntrinsics intrinsics;
  intrinsics.fx = 5.25;
  intrinsics.fy = 5.5;
  intrinsics.cx = 3.0;
  intrinsics.cy = 2.0;
  intrinsics.width = frame.width;
  intrinsics.height = frame.height;
  return intrinsics;
}

} // namespace

// ---------------------------------------------------------------------------------------------------------------
// ViSP .bin

TEST_F(DepthFrameIoTest, VispCastleSimuFrame)
{
  const DepthFrame frame = pcl::cad_tracking::loadVispDepthBin(castle_simu_depth, castle_simu_scale_m_per_unit);
  EXPECT_EQ(frame.width, 640);
  EXPECT_EQ(frame.height, 480);
  EXPECT_EQ(frame.countValid(), 48223u);
  float min_m = 0.0f;
  float max_m = 0.0f;
  depthRange(frame, min_m, max_m);
  EXPECT_NEAR(min_m, 16070 * castle_simu_scale_m_per_unit, 1e-6); // 0.4904 m
  EXPECT_NEAR(max_m, 24639 * castle_simu_scale_m_per_unit, 1e-6); // 0.7519 m

  const Bytes bytes = readBytes(castle_simu_depth);
  EXPECT_EQ(rawVispValue(bytes, 320, 240), 16673u);
  EXPECT_NEAR(frame.at(320, 240), 16673 * castle_simu_scale_m_per_unit, 1e-6); // 0.5088 m
  // The first valid pixel in row-major order, and its left neighbour which is missing.
  EXPECT_EQ(rawVispValue(bytes, 72, 109), 23199u);
  EXPECT_NEAR(frame.at(72, 109), 23199 * castle_simu_scale_m_per_unit, 1e-6);
  EXPECT_TRUE(std::isnan(frame.at(71, 109)));
}

TEST_F(DepthFrameIoTest, VispCastelFrame)
{
  const DepthFrame frame = pcl::cad_tracking::loadDepthFrame(castel_depth, castel_scale_m_per_unit);
  EXPECT_EQ(frame.width, 640);
  EXPECT_EQ(frame.height, 480);
  EXPECT_EQ(frame.countValid(), 173481u);
  float min_m = 0.0f;
  float max_m = 0.0f;
  depthRange(frame, min_m, max_m);
  EXPECT_NEAR(min_m, 1443 * castel_scale_m_per_unit, 1e-6); // 0.1804 m
  EXPECT_NEAR(max_m, 6564 * castel_scale_m_per_unit, 1e-6); // 0.8204 m
  const Bytes bytes = readBytes(castel_depth);
  EXPECT_EQ(rawVispValue(bytes, 320, 240), 2260u);
  EXPECT_NEAR(frame.at(320, 240), 2260 * castel_scale_m_per_unit, 1e-6);
  EXPECT_EQ(rawVispValue(bytes, 257, 37), 6544u);
  EXPECT_NEAR(frame.at(257, 37), 6544 * castel_scale_m_per_unit, 1e-6);
}

TEST_F(DepthFrameIoTest, VispRoundTrip)
{
  const double scale = 0.0001;
  const DepthFrame frame = makeTestFrame(scale);
  const std::string file = path("frame.bin");
  pcl::cad_tracking::saveVispDepthBin(file, frame, scale);
  EXPECT_EQ(readBytes(file).size(), 8u + 2u * 7u * 5u);
  const DepthFrame loaded = pcl::cad_tracking::loadVispDepthBin(file, scale);
  expectSameMissing(frame, loaded);
  for (std::size_t i = 0; i < frame.depth_m.size(); ++i)
    if (!std::isnan(frame.depth_m[i])) {
      EXPECT_NEAR(loaded.depth_m[i], frame.depth_m[i], 1e-6) << i;
    }
  // Header order: height first; pixel (u, v) at 8 + 2 (v width + u), little-endian.
  const Bytes bytes = readBytes(file);
  EXPECT_EQ(bytes[0], 5u);
  EXPECT_EQ(bytes[4], 7u);
  EXPECT_EQ(rawVispValue(bytes, 2, 3), 1000u + 37u * 2u + 211u * 3u);
}

TEST_F(DepthFrameIoTest, VispBadInput)
{
  const std::string missing = path("missing.bin");
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadVispDepthBin(missing, 0.001); }, missing), "cannot open"));
  const std::string empty = write("empty.bin", Bytes{});
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadVispDepthBin(empty, 0.001); }, empty), "empty"));
  const std::string tiny = write("tiny.bin", Bytes{1, 2, 3});
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadVispDepthBin(tiny, 0.001); }, tiny), "3 bytes"));

  const Bytes real = readBytes(castle_simu_depth);
  const std::string truncated = write("truncated.bin", Bytes(real.begin(), real.begin() + 1000));
  InputError error = expectInputError([&] { pcl::cad_tracking::loadVispDepthBin(truncated, 0.001); }, truncated);
  EXPECT_TRUE(contains(error, "truncated")) << error.what();
  EXPECT_TRUE(contains(error, "614408 bytes")) << error.what();
  EXPECT_TRUE(contains(error, "1000 bytes")) << error.what();

  Bytes longer = real;
  longer.insert(longer.end(), {0, 0});
  const std::string trailing = write("trailing.bin", longer);
  error = expectInputError([&] { pcl::cad_tracking::loadVispDepthBin(trailing, 0.001); }, trailing);
  EXPECT_TRUE(contains(error, "trailing")) << error.what();
  EXPECT_TRUE(contains(error, "614410 bytes")) << error.what();

  // A header claiming 4294967295 x 4294967295 must be rejected from the file size, before any allocation.
  const std::string absurd = write("absurd.bin", Bytes{0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 1, 2});
  error = expectInputError([&] { pcl::cad_tracking::loadVispDepthBin(absurd, 0.001); }, absurd);
  EXPECT_TRUE(contains(error, "4294967295 rows x 4294967295 columns")) << error.what();
  EXPECT_TRUE(contains(error, "10 bytes")) << error.what();

  const std::string zero = write("zero.bin", Bytes{0, 0, 0, 0, 5, 0, 0, 0});
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadVispDepthBin(zero, 0.001); }, zero), "empty"));

  EXPECT_THROW(pcl::cad_tracking::loadVispDepthBin(castel_depth, 0.0), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------------------------
// PNG

TEST_F(DepthFrameIoTest, PngRoundTripExactToOneUnit)
{
  const double units_per_metre = 5000.0; // TUM RGB-D
  DepthFrame frame = makeTestFrame(1.0 / units_per_metre);
  frame.at(1, 0) = 0.123456f; // between two units: rounds to nearest (617.28 -> 617)
  frame.at(2, 0) = 20.0f;     // 100000 units: not representable in 16 bits -> missing
  frame.at(3, 0) = -1.0f;     // negative: missing
  frame.at(4, 0) = 0.00005f;  // 0.25 units rounds to 0: missing
  const std::string file = path("depth.png");
  pcl::cad_tracking::saveDepthPng(file, frame, units_per_metre);
  const DepthFrame loaded = pcl::cad_tracking::loadDepthPng(file, units_per_metre);
  ASSERT_EQ(loaded.width, 7);
  ASSERT_EQ(loaded.height, 5);
  EXPECT_NEAR(loaded.at(1, 0), 617.0 / units_per_metre, 1e-7);
  EXPECT_TRUE(std::isnan(loaded.at(2, 0)));
  EXPECT_TRUE(std::isnan(loaded.at(3, 0)));
  EXPECT_TRUE(std::isnan(loaded.at(4, 0)));
  for (int v = 0; v < frame.height; ++v)
    for (int u = 0; u < frame.width; ++u) {
      if (v == 0 && u >= 1 && u <= 4)
        continue;
      if (std::isnan(frame.at(u, v))) {
        EXPECT_TRUE(std::isnan(loaded.at(u, v))) << u << ", " << v;
        continue;
      }
      EXPECT_NEAR(loaded.at(u, v), frame.at(u, v), 0.5 / units_per_metre) << u << ", " << v;
      EXPECT_NEAR(loaded.at(u, v), (1000 + 37 * u + 211 * v) / units_per_metre, 1e-7) << u << ", " << v;
    }
}

TEST_F(DepthFrameIoTest, PngReadsIndependentlyEncodedFileTopRowFirst)
{
  // 3 x 2, top row 1000 2000 0, bottom row 65535 1 300 (raw units); big-endian samples.
  const std::string file = write("independent.png", makePng(3, 2, 16, 0, 1, {1000, 2000, 0, 65535, 1, 300}));
  const DepthFrame frame = pcl::cad_tracking::loadDepthFrame(file, 1000.0);
  ASSERT_EQ(frame.width, 3);
  ASSERT_EQ(frame.height, 2);
  EXPECT_FLOAT_EQ(frame.at(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(frame.at(1, 0), 2.0f);
  EXPECT_TRUE(std::isnan(frame.at(2, 0)));
  EXPECT_FLOAT_EQ(frame.at(0, 1), 65.535f);
  EXPECT_FLOAT_EQ(frame.at(1, 1), 0.001f);
  EXPECT_FLOAT_EQ(frame.at(2, 1), 0.3f);
  EXPECT_EQ(frame.countValid(), 5u);
}

TEST_F(DepthFrameIoTest, PngBadInput)
{
  const std::string missing = path("missing.png");
  expectInputError([&] { pcl::cad_tracking::loadDepthPng(missing, 1000.0); }, missing);
  const std::string empty = write("empty.png", Bytes{});
  expectInputError([&] { pcl::cad_tracking::loadDepthPng(empty, 1000.0); }, empty);
  const std::string text = write("text.png", std::string("this is not an image\n"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadDepthPng(text, 1000.0); }, text), "not a PNG"));

  const std::string gray8 = write("gray8.png", makePng(2, 2, 8, 0, 1, {1, 2, 3, 4}));
  InputError error = expectInputError([&] { pcl::cad_tracking::loadDepthPng(gray8, 1000.0); }, gray8);
  EXPECT_TRUE(contains(error, "expected a 16-bit single-channel depth PNG, got 8-bit grayscale")) << error.what();
  const std::string rgb8 = write("rgb8.png", makePng(1, 1, 8, 2, 3, {10, 20, 30}));
  error = expectInputError([&] { pcl::cad_tracking::loadDepthPng(rgb8, 1000.0); }, rgb8);
  EXPECT_TRUE(contains(error, "got 8-bit RGB")) << error.what();
  const std::string rgb16 = write("rgb16.png", makePng(1, 1, 16, 2, 3, {10, 20, 30}));
  EXPECT_TRUE(
      contains(expectInputError([&] { pcl::cad_tracking::loadDepthPng(rgb16, 1000.0); }, rgb16), "got 16-bit RGB"));

  // Truncated and corrupt files come back as InputErrors without libpng printing anything.
  DepthFrame frame = makeTestFrame(0.001);
  const std::string good = path("good.png");
  pcl::cad_tracking::saveDepthPng(good, frame, 1000.0);
  const Bytes bytes = readBytes(good);
  ::testing::internal::CaptureStderr();
  for (const std::size_t keep : {std::size_t{12}, std::size_t{40}, bytes.size() / 2, bytes.size() - 6}) {
    const std::string truncated = write("truncated_" + std::to_string(keep) + ".png",
                                        Bytes(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(keep)));
    expectInputError([&] { pcl::cad_tracking::loadDepthPng(truncated, 1000.0); }, truncated);
  }
  // Inside IDAT (the last data byte before IDAT's CRC and the 12-byte IEND): zlib's checksum no longer matches.
  Bytes corrupt = bytes;
  corrupt[bytes.size() - 17] ^= 0xFF;
  const std::string corrupt_file = write("corrupt.png", corrupt);
  error = expectInputError([&] { pcl::cad_tracking::loadDepthPng(corrupt_file, 1000.0); }, corrupt_file);
  EXPECT_TRUE(contains(error, "corrupt")) << error.what();
  Bytes bad_header = bytes;
  bad_header[16] = 0xFF; // width's high byte: IHDR's CRC fails
  const std::string bad_header_file = write("bad_header.png", bad_header);
  expectInputError([&] { pcl::cad_tracking::loadDepthPng(bad_header_file, 1000.0); }, bad_header_file);
  EXPECT_EQ(::testing::internal::GetCapturedStderr(), "");
}

// ---------------------------------------------------------------------------------------------------------------
// PCD

TEST_F(DepthFrameIoTest, PcdRoundTripXyzAndXyzrgba)
{
  const DepthFrame frame = makeTestFrame(0.000123);
  for (const PcdPointType type : {PcdPointType::xyz, PcdPointType::xyzrgba}) {
    const std::string file = path(type == PcdPointType::xyz ? "xyz.pcd" : "xyzrgba.pcd");
    pcl::cad_tracking::saveOrganizedPcd(file, frame, intrinsicsFor(frame), type);
    const DepthFrame loaded = pcl::cad_tracking::loadDepthFrame(file, 0.0);
    expectSameMissing(frame, loaded);
    for (std::size_t i = 0; i < frame.depth_m.size(); ++i)
      if (!std::isnan(frame.depth_m[i])) {
        EXPECT_EQ(loaded.depth_m[i], frame.depth_m[i]) << i; // binary PCD keeps the float bits
      }
  }
}

TEST_F(DepthFrameIoTest, PcdOfEveryDataKindPclWritesReadsTheSameZAsPclsReader)
{
  // The library reads PCD bodies itself (depth_frame_io.cpp); PCL's writer and reader are the reference. A 7 x 5
  // PointXYZRGBA cloud (z first among no field: x, y, z, rgba) with NaN and non-positive points, in all three kinds.
  pcl::PointCloud<pcl::PointXYZRGBA> cloud(7, 5);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    pcl::PointXYZRGBA& point = cloud[i];
    point.x = 0.01f * static_cast<float>(i);
    point.y = -0.02f * static_cast<float>(i);
    point.z = i % 6 == 0 ? std::numeric_limits<float>::quiet_NaN() : i % 11 == 0 ? -0.5f : 0.4f + 0.0137f * i;
    point.rgba = 0xFF102030u + static_cast<std::uint32_t>(i);
  }
  cloud.is_dense = false;
  const std::string ascii = path("ascii.pcd"), binary = path("binary.pcd"), compressed = path("compressed.pcd");
  ASSERT_EQ(pcl::io::savePCDFileASCII(ascii, cloud), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinary(binary, cloud), 0);
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(compressed, cloud), 0);
  for (const std::string& file : {ascii, binary, compressed}) {
    pcl::PointCloud<pcl::PointXYZRGBA> reference;
    ASSERT_EQ(pcl::io::loadPCDFile(file, reference), 0) << file;
    const DepthFrame frame = pcl::cad_tracking::loadOrganizedPcd(file);
    ASSERT_EQ(frame.width, 7);
    ASSERT_EQ(frame.height, 5);
    for (std::size_t i = 0; i < reference.size(); ++i) {
      const float z = reference[i].z;
      if (std::isfinite(z) && z > 0.0f)
        EXPECT_EQ(frame.depth_m[i], z) << file << " point " << i;
      else
        EXPECT_TRUE(std::isnan(frame.depth_m[i])) << file << " point " << i;
    }
  }

  // Damaged LZF data is refused with what is wrong, never read past.
  std::ifstream in(compressed, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t data = bytes.find("DATA binary_compressed\n") + std::string("DATA binary_compressed\n").size();
  std::string cut = bytes;
  cut[data + 8] = static_cast<char>(0xFF); // the first control byte: a back reference before the start
  const std::string damaged = write("damaged.pcd", cut);
  const InputError error = expectInputError([&] { pcl::cad_tracking::loadOrganizedPcd(damaged); }, damaged);
  EXPECT_TRUE(contains(error, "corrupt PCD: the binary_compressed data holds a back reference")) << error.what();
  // A claim LZF cannot expand to: 1 byte of data announcing the whole cloud (560 bytes).
  std::string tiny = bytes.substr(0, data);
  const std::uint32_t sizes[2] = {1, static_cast<std::uint32_t>(cloud.size() * 16)};
  tiny.append(reinterpret_cast<const char*>(sizes), sizeof(sizes));
  tiny.append(1, '\0');
  const std::string implausible = write("implausible.pcd", tiny);
  const InputError claim = expectInputError([&] { pcl::cad_tracking::loadOrganizedPcd(implausible); }, implausible);
  EXPECT_TRUE(contains(claim, "bytes of LZF data cannot hold")) << claim.what();
  // A z that is not a 32-bit float is named.
  const std::string doubles = write("double_z.pcd", std::string("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 8\nTYPE F F F\n"
                                                               "COUNT 1 1 1\nWIDTH 2\nHEIGHT 2\nPOINTS 4\n"
                                                               "DATA ascii\n0 0 1\n0 0 1\n0 0 1\n0 0 1\n"));
  const InputError z = expectInputError([&] { pcl::cad_tracking::loadOrganizedPcd(doubles); }, doubles);
  EXPECT_TRUE(contains(z, "a depth frame needs a 32-bit float z")) << z.what();
}

TEST_F(DepthFrameIoTest, PcdReadsHandWrittenOrganizedCloud)
{
  // 2 x 2 ASCII cloud with rgb; a NaN point and a zero-depth point are both missing.
  const std::string file = write("hand.pcd", std::string("# .PCD v0.7 - Point Cloud Data file format\n"
                                                         "VERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\n"
                                                         "TYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 2\nHEIGHT 2\n"
                                                         "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\nDATA ascii\n"
                                                         "-0.1 -0.1 1.5 0\n0.1 -0.1 1.25 0\n"
                                                         "nan nan nan 0\n0 0 0 0\n"));
  const DepthFrame frame = pcl::cad_tracking::loadOrganizedPcd(file);
  ASSERT_EQ(frame.width, 2);
  ASSERT_EQ(frame.height, 2);
  EXPECT_FLOAT_EQ(frame.at(0, 0), 1.5f);
  EXPECT_FLOAT_EQ(frame.at(1, 0), 1.25f);
  EXPECT_TRUE(std::isnan(frame.at(0, 1)));
  EXPECT_TRUE(std::isnan(frame.at(1, 1)));
}

TEST_F(DepthFrameIoTest, PcdBadInput)
{
  const std::string missing = path("missing.pcd");
  expectInputError([&] { pcl::cad_tracking::loadOrganizedPcd(missing); }, missing);
  const std::string empty = write("empty.pcd", Bytes{});
  expectInputError([&] { pcl::cad_tracking::loadOrganizedPcd(empty); }, empty);
  const std::string garbage = write("garbage.pcd", std::string("this is not a point cloud\n"));
  expectInputError([&] { pcl::cad_tracking::loadOrganizedPcd(garbage); }, garbage);

  const std::string unorganized = write("unorganized.pcd", std::string("VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\n"
                                                                       "TYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
                                                                       "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n"
                                                                       "DATA ascii\n0 0 1\n0 1 1\n1 0 1\n"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadOrganizedPcd(unorganized); }, unorganized),
                       "unorganized"));

  const DepthFrame frame = makeTestFrame(0.001);
  const std::string good = path("good.pcd");
  pcl::cad_tracking::saveOrganizedPcd(good, frame, intrinsicsFor(frame));
  const Bytes bytes = readBytes(good);
  const std::string truncated = write("truncated.pcd", Bytes(bytes.begin(), bytes.end() - 20));
  expectInputError([&] { pcl::cad_tracking::loadOrganizedPcd(truncated); }, truncated);

  const std::string no_z = write("no_z.pcd", std::string("VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\n"
                                                         "WIDTH 2\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 4\n"
                                                         "DATA ascii\n0 0\n0 0\n0 0\n0 0\n"));
  expectInputError([&] { pcl::cad_tracking::loadOrganizedPcd(no_z); }, no_z);
}

TEST_F(DepthFrameIoTest, DispatchOnExtension)
{
  const std::string other = write("frame.exr", std::string("x"));
  EXPECT_TRUE(contains(expectInputError([&] { pcl::cad_tracking::loadDepthFrame(other, 1.0); }, other),
                       "unknown depth file extension"));
  const DepthFrame frame = makeTestFrame(0.001);
  const std::string upper = path("FRAME.PNG");
  pcl::cad_tracking::saveDepthPng(upper, frame, 1000.0);
  EXPECT_EQ(pcl::cad_tracking::loadDepthFrame(upper, 1000.0).countValid(), frame.countValid());
}
