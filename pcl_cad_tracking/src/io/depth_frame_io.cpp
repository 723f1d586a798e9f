#include <pcl/cad_tracking/depth/depth_frame_conversions.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/input_error.h>

#include "../common/text_parsing.h"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <png.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace {

/** Largest image side any reader accepts; far beyond depth sensors, small enough that a lying header cannot make us
 * allocate gigabytes. */
constexpr std::uint32_t max_side_px = 1u << 15;

void
requirePositiveFinite(double value, const char* what)
{
  if (!(value > 0.0) || !std::isfinite(value))
    throw std::invalid_argument(std::string(what) + " must be positive and finite, got " + std::to_string(value));
}

void
requireNonEmpty(const DepthFrame& frame, const char* what)
{
  if (frame.width <= 0 || frame.height <= 0 ||
      frame.depth_m.size() != static_cast<std::size_t>(frame.width) * static_cast<std::size_t>(frame.height))
    throw std::invalid_argument(std::string(what) + ": the frame is empty or its size does not match its data");
}

/** Opens `path` for binary reading and returns its size in bytes; missing and empty files are InputErrors. */
std::uint64_t
openForReading(const std::string& path, std::ifstream& file)
{
  file.open(path, std::ios::binary);
  if (!file)
    throw InputError(path, 0, "cannot open the file (missing or unreadable)");
  file.seekg(0, std::ios::end);
  const std::streamoff size = file.tellg();
  file.seekg(0, std::ios::beg);
  if (size < 0)
    throw InputError(path, 0, "cannot determine the file size");
  if (size == 0)
    throw InputError(path, 0, "the file is empty");
  return static_cast<std::uint64_t>(size);
}

std::vector<unsigned char>
readWholeFile(const std::string& path)
{
  std::ifstream file;
  const std::uint64_t size = openForReading(path, file);
  std::vector<unsigned char> bytes(static_cast<std::size_t>(size));
  file.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
  if (static_cast<std::uint64_t>(file.gcount()) != size)
    throw InputError(path, 0, "read error");
  return bytes;
}

/** Raw sensor units for a depth, or 0 (missing) where the depth cannot be represented. */
std::uint16_t
toRawUnits(float depth_m, double units_per_metre)
{
  if (!std::isfinite(depth_m) || depth_m <= 0.0f)
    return 0;
  const double units = std::round(static_cast<double>(depth_m) * units_per_metre);
  if (units < 1.0 || units > 65535.0)
    return 0;
  return static_cast<std::uint16_t>(units);
}

// ---------------------------------------------------------------------------------------------------------------
// libpng glue. libpng reports errors by longjmp; the functions that call setjmp hold only trivially destructible
// locals, so no destructor is skipped, and turn the jump into a return value that the C++ callers turn into an
// InputError. The error and warning callbacks keep libpng from printing to stderr.

struct PngErrorState
{
  char message[256] = {};
};

struct PngMemorySource
{
  const unsigned char* data = nullptr;
  std::size_t size = 0;
  std::size_t offset = 0;
};

void
pngError(png_structp png, png_const_charp message)
{
  auto* state = static_cast<PngErrorState*>(png_get_error_ptr(png));
  std::snprintf(state->message, sizeof(state->message), "%s", message);
  png_longjmp(png, 1);
}

void
pngWarning(png_structp, png_const_charp)
{}

void
pngReadFromMemory(png_structp png, png_bytep out, png_size_t length)
{
  auto* source = static_cast<PngMemorySource*>(png_get_io_ptr(png));
  if (length > source->size - source->offset)
    png_error(png, "the file ends early (truncated)");
  std::memcpy(out, source->data + source->offset, length);
  source->offset += length;
}

struct PngHeader
{
  png_uint_32 width = 0;
  png_uint_32 height = 0;
  int bit_depth = 0;
  int color_type = 0;
  png_size_t row_bytes = 0;
};

bool
readPngHeader(png_structp png, png_infop info, PngHeader* header)
{
  if (setjmp(png_jmpbuf(png)))
    return false;
  png_read_info(png, info);
  header->width = png_get_image_width(png, info);
  header->height = png_get_image_height(png, info);
  header->bit_depth = png_get_bit_depth(png, info);
  header->color_type = png_get_color_type(png, info);
  header->row_bytes = png_get_rowbytes(png, info);
  return true;
}

bool
readPngRows(png_structp png, png_infop info, png_bytepp rows)
{
  if (setjmp(png_jmpbuf(png)))
    return false;
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  png_read_image(png, rows);
  png_read_end(png, nullptr); // reaches IEND, so a file cut after the image data is still reported as truncated
  return true;
}

bool
writePng(png_structp png, png_infop info, std::FILE* file, png_uint_32 width, png_uint_32 height, png_bytepp rows,
         int zlib_level)
{
  if (setjmp(png_jmpbuf(png)))
    return false;
  png_init_io(png, file);
  if (zlib_level >= 0)
    png_set_compression_level(png, zlib_level);
  png_set_IHDR(png, info, width, height, 16, PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  png_write_image(png, rows);
  png_write_end(png, nullptr);
  return true;
}

std::string
describePngKind(int bit_depth, int color_type)
{
  std::string colour;
  switch (color_type) {
  case PNG_COLOR_TYPE_GRAY:
    colour = "grayscale";
    break;
  case PNG_COLOR_TYPE_GRAY_ALPHA:
    colour = "grayscale+alpha";
    break;
  case PNG_COLOR_TYPE_RGB:
    colour = "RGB";
    break;
  case PNG_COLOR_TYPE_RGB_ALPHA:
    colour = "RGBA";
    break;
  case PNG_COLOR_TYPE_PALETTE:
    colour = "palette";
    break;
  default:
    colour = "colour type " + std::to_string(color_type);
  }
  return std::to_string(bit_depth) + "-bit " + colour;
}

struct PngReadHandles
{
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngReadHandles()
  {
    png_destroy_read_struct(&png, info != nullptr ? &info : nullptr, nullptr);
  }
};

struct PngWriteHandles
{
  png_structp png = nullptr;
  png_infop info = nullptr;
  ~PngWriteHandles()
  {
    png_destroy_write_struct(&png, info != nullptr ? &info : nullptr);
  }
};

struct FileCloser
{
  void operator()(std::FILE* file) const
  {
    std::fclose(file);
  }
};

} // namespace

// -----------------------------------------------------------------------------------------------------------------
// ViSP .bin

DepthFrame
loadVispDepthBin(const std::string& path, double depth_scale_m_per_unit)
{
  requirePositiveFinite(depth_scale_m_per_unit, "loadVispDepthBin: depth_scale_m_per_unit");
  std::ifstream file;
  const std::uint64_t file_bytes = openForReading(path, file);
  constexpr std::uint64_t header_bytes = 8;
  if (file_bytes < header_bytes)
    throw InputError(path, 0,
                     "truncated: too short for the 8-byte header (height, width), the file has " +
                         std::to_string(file_bytes) + " bytes");
  std::array<unsigned char, header_bytes> header{};
  file.read(reinterpret_cast<char*>(header.data()), header_bytes);
  const auto readUint32 = [&header](std::size_t at) {
    return static_cast<std::uint32_t>(header[at]) | static_cast<std::uint32_t>(header[at + 1]) << 8 |
           static_cast<std::uint32_t>(header[at + 2]) << 16 | static_cast<std::uint32_t>(header[at + 3]) << 24;
  };
  const std::uint32_t height = readUint32(0);
  const std::uint32_t width = readUint32(4);
  // 64-bit arithmetic: a lying header (up to 2^32 x 2^32) must not wrap around.
  const std::uint64_t expected_bytes = header_bytes + 2ull * width * height;
  const std::string claim = "the header claims " + std::to_string(height) + " rows x " + std::to_string(width) +
                            " columns, i.e. " + std::to_string(expected_bytes) + " bytes, but the file has " +
                            std::to_string(file_bytes) + " bytes";
  if (width == 0 || height == 0)
    throw InputError(path, 0, "empty image: " + claim);
  if (file_bytes < expected_bytes)
    throw InputError(path, 0, "truncated or corrupt header: " + claim);
  if (file_bytes > expected_bytes)
    throw InputError(path, 0, "trailing bytes after the image (or a corrupt header): " + claim);
  if (width > max_side_px || height > max_side_px)
    throw InputError(path, 0, "implausible image size " + std::to_string(width) + " x " + std::to_string(height));

  std::vector<unsigned char> raw(static_cast<std::size_t>(expected_bytes - header_bytes));
  file.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size()));
  if (static_cast<std::size_t>(file.gcount()) != raw.size())
    throw InputError(path, 0, "read error");

  DepthFrame frame(static_cast<int>(width), static_cast<int>(height));
  for (std::size_t i = 0; i < frame.depth_m.size(); ++i) {
    const unsigned value = static_cast<unsigned>(raw[2 * i]) | static_cast<unsigned>(raw[2 * i + 1]) << 8;
    if (value != 0)
      frame.depth_m[i] = static_cast<float>(value * depth_scale_m_per_unit);
  }
  return frame;
}

void
saveVispDepthBin(const std::string& path, const DepthFrame& frame, double depth_scale_m_per_unit)
{
  requirePositiveFinite(depth_scale_m_per_unit, "saveVispDepthBin: depth_scale_m_per_unit");
  requireNonEmpty(frame, "saveVispDepthBin");
  std::vector<unsigned char> bytes(8 + 2 * frame.depth_m.size());
  const auto writeUint32 = [&bytes](std::size_t at, std::uint32_t value) {
    for (int i = 0; i < 4; ++i)
      bytes[at + static_cast<std::size_t>(i)] = static_cast<unsigned char>(value >> (8 * i));
  };
  writeUint32(0, static_cast<std::uint32_t>(frame.height));
  writeUint32(4, static_cast<std::uint32_t>(frame.width));
  const double units_per_metre = 1.0 / depth_scale_m_per_unit;
  for (std::size_t i = 0; i < frame.depth_m.size(); ++i) {
    const std::uint16_t value = toRawUnits(frame.depth_m[i], units_per_metre);
    bytes[8 + 2 * i] = static_cast<unsigned char>(value & 0xFF);
    bytes[8 + 2 * i + 1] = static_cast<unsigned char>(value >> 8);
  }
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  file.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  file.close();
  if (!file)
    throw std::runtime_error("saveVispDepthBin: cannot write " + path);
}

// -----------------------------------------------------------------------------------------------------------------
// PNG

DepthFrame
loadDepthPng(const std::string& path, double units_per_metre)
{
  requirePositiveFinite(units_per_metre, "loadDepthPng: units_per_metre");
  const std::vector<unsigned char> bytes = readWholeFile(path);
  constexpr std::size_t signature_bytes = 8;
  if (bytes.size() < signature_bytes || png_sig_cmp(bytes.data(), 0, signature_bytes) != 0)
    throw InputError(path, 0, "not a PNG file (the PNG signature is missing)");

  PngErrorState error_state;
  PngMemorySource source{bytes.data(), bytes.size(), 0};
  PngReadHandles handles;
  handles.png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &error_state, pngError, pngWarning);
  if (handles.png == nullptr)
    throw std::runtime_error("loadDepthPng: libpng could not allocate a reader");
  handles.info = png_create_info_struct(handles.png);
  if (handles.info == nullptr)
    throw std::runtime_error("loadDepthPng: libpng could not allocate an info struct");
  png_set_read_fn(handles.png, &source, pngReadFromMemory);
  png_set_user_limits(handles.png, max_side_px, max_side_px);

  PngHeader header;
  if (!readPngHeader(handles.png, handles.info, &header))
    throw InputError(path, 0, std::string("corrupt PNG: ") + error_state.message);
  if (header.bit_depth != 16 || header.color_type != PNG_COLOR_TYPE_GRAY)
    throw InputError(path, 0,
                     "expected a 16-bit single-channel depth PNG, got " +
                         describePngKind(header.bit_depth, header.color_type));
  if (header.row_bytes != 2 * static_cast<png_size_t>(header.width))
    throw InputError(path, 0, "corrupt PNG: unexpected row size");

  std::vector<unsigned char> pixels(header.row_bytes * header.height);
  std::vector<png_bytep> rows(header.height);
  for (png_uint_32 v = 0; v < header.height; ++v)
    rows[v] = pixels.data() + static_cast<std::size_t>(v) * header.row_bytes;
  if (!readPngRows(handles.png, handles.info, rows.data()))
    throw InputError(path, 0, std::string("corrupt or truncated PNG: ") + error_state.message);

  // PNG stores the top row first, like DepthFrame; samples are big-endian.
  DepthFrame frame(static_cast<int>(header.width), static_cast<int>(header.height));
  for (std::size_t i = 0; i < frame.depth_m.size(); ++i) {
    const unsigned value = static_cast<unsigned>(pixels[2 * i]) << 8 | static_cast<unsigned>(pixels[2 * i + 1]);
    if (value != 0)
      frame.depth_m[i] = static_cast<float>(value / units_per_metre);
  }
  return frame;
}

void
saveDepthPng(const std::string& path, const DepthFrame& frame, double units_per_metre, int zlib_level)
{
  requirePositiveFinite(units_per_metre, "saveDepthPng: units_per_metre");
  if (zlib_level < -1 || zlib_level > 9)
    throw std::invalid_argument("saveDepthPng: zlib_level must be -1 (default) or 0-9, not " +
                                std::to_string(zlib_level));
  requireNonEmpty(frame, "saveDepthPng");
  const std::size_t row_bytes = 2 * static_cast<std::size_t>(frame.width);
  std::vector<unsigned char> pixels(row_bytes * static_cast<std::size_t>(frame.height));
  for (std::size_t i = 0; i < frame.depth_m.size(); ++i) {
    const std::uint16_t value = toRawUnits(frame.depth_m[i], units_per_metre);
    pixels[2 * i] = static_cast<unsigned char>(value >> 8);
    pixels[2 * i + 1] = static_cast<unsigned char>(value & 0xFF);
  }
  std::vector<png_bytep> rows(static_cast<std::size_t>(frame.height));
  for (std::size_t v = 0; v < rows.size(); ++v)
    rows[v] = pixels.data() + v * row_bytes;

  std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "wb"));
  if (!file)
    throw std::runtime_error("saveDepthPng: cannot open " + path + " for writing");
  PngErrorState error_state;
  PngWriteHandles handles;
  handles.png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &error_state, pngError, pngWarning);
  if (handles.png == nullptr)
    throw std::runtime_error("saveDepthPng: libpng could not allocate a writer");
  handles.info = png_create_info_struct(handles.png);
  if (handles.info == nullptr)
    throw std::runtime_error("saveDepthPng: libpng could not allocate an info struct");
  if (!writePng(handles.png, handles.info, file.get(), static_cast<png_uint_32>(frame.width),
                static_cast<png_uint_32>(frame.height), rows.data(), zlib_level))
    throw std::runtime_error("saveDepthPng: cannot write " + path + ": " + error_state.message);
  if (std::fclose(file.release()) != 0)
    throw std::runtime_error("saveDepthPng: cannot write " + path);
}

// -----------------------------------------------------------------------------------------------------------------
// PCD

namespace {

template <typename PointT>
DepthFrame
readOrganizedCloud(const std::string& path, pcl::PCDReader& reader)
{
  pcl::PointCloud<PointT> cloud;
  int result = -1;
  try {
    result = reader.read(path, cloud);
  } catch (const std::exception& error) {
    throw InputError(path, 0, std::string("cannot read the PCD: ") + error.what());
  }
  if (result < 0)
    throw InputError(path, 0, "cannot read the PCD (malformed or truncated; PCL error " + std::to_string(result) + ")");
  if (cloud.height <= 1 || cloud.size() != static_cast<std::size_t>(cloud.width) * cloud.height)
    throw InputError(path, 0,
                     "the point cloud is unorganized (" + std::to_string(cloud.width) + " x " +
                         std::to_string(cloud.height) + "); a depth frame needs an organized cloud, height > 1");
  DepthFrame frame(static_cast<int>(cloud.width), static_cast<int>(cloud.height));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float z = cloud[i].z;
    if (std::isfinite(z) && z > 0.0f)
      frame.depth_m[i] = z;
  }
  return frame;
}

} // namespace

DepthFrame
loadOrganizedPcd(const std::string& path)
{
  {
    // PCL reports a missing or empty file only on the console; check first for a clear InputError.
    std::ifstream probe;
    openForReading(path, probe);
  }
  pcl::PCDReader reader;
  pcl::PCLPointCloud2 header;
  Eigen::Vector4f origin;
  Eigen::Quaternionf orientation;
  int pcd_version = 0;
  int data_type = 0;
  unsigned int data_index = 0;
  int result = -1;
  try {
    result = reader.readHeader(path, header, origin, orientation, pcd_version, data_type, data_index);
  } catch (const std::exception& error) {
    throw InputError(path, 0, std::string("malformed PCD header: ") + error.what());
  }
  if (result < 0)
    throw InputError(path, 0, "malformed PCD header (PCL error " + std::to_string(result) + ")");
  const auto hasField = [&header](const std::string& name) {
    return std::any_of(header.fields.begin(), header.fields.end(),
                       [&name](const pcl::PCLPointField& field) { return field.name == name; });
  };
  if (!hasField("x") || !hasField("y") || !hasField("z"))
    throw InputError(path, 0, "the PCD has no x, y, z fields");
  if (header.height <= 1)
    throw InputError(path, 0,
                     "the point cloud is unorganized (width " + std::to_string(header.width) + ", height " +
                         std::to_string(header.height) + "); a depth frame needs an organized cloud, height > 1");
  if (header.width > max_side_px || header.height > max_side_px)
    throw InputError(path, 0,
                     "implausible organized cloud size " + std::to_string(header.width) + " x " +
                         std::to_string(header.height));
  if (hasField("rgba") || hasField("rgb"))
    return readOrganizedCloud<pcl::PointXYZRGBA>(path, reader);
  return readOrganizedCloud<pcl::PointXYZ>(path, reader);
}

namespace {

template <typename PointT>
void
writeCloud(const std::string& path, const pcl::PointCloud<PointT>& cloud)
{
  int result = -1;
  try {
    result = pcl::io::savePCDFileBinary(path, cloud);
  } catch (const std::exception& error) {
    throw std::runtime_error("saveOrganizedPcd: cannot write " + path + ": " + error.what());
  }
  if (result != 0)
    throw std::runtime_error("saveOrganizedPcd: cannot write " + path);
}

} // namespace

void
saveOrganizedPcd(const std::string& path, const DepthFrame& frame, const CameraIntrinsics& intrinsics,
                 PcdPointType point_type)
{
  requireNonEmpty(frame, "saveOrganizedPcd");
  pcl::PointCloud<pcl::PointXYZ> cloud; // throws std::invalid_argument when the sizes differ
  depthFrameToPointCloud(frame, intrinsics, cloud);
  if (point_type == PcdPointType::xyzrgba) {
    pcl::PointCloud<pcl::PointXYZRGBA> coloured;
    pcl::copyPointCloud(cloud, coloured);
    for (auto& point : coloured)
      point.rgba = 0xFF808080u;
    writeCloud(path, coloured);
  } else {
    writeCloud(path, cloud);
  }
}

// -----------------------------------------------------------------------------------------------------------------

DepthFrame
loadDepthFrame(const std::string& path, double scale_or_units)
{
  const std::string extension = detail::lowerCaseExtension(path);
  if (extension == ".bin")
    return loadVispDepthBin(path, scale_or_units);
  if (extension == ".png")
    return loadDepthPng(path, scale_or_units);
  if (extension == ".pcd")
    return loadOrganizedPcd(path);
  throw InputError(path, 0, "unknown depth file extension '" + extension + "' (expected .bin for ViSP, .png or .pcd)");
}

} // namespace cad_tracking
} // namespace pcl
