#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/depth/depth_frame_conversions.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>

#include "../common/file_checks.h"
#include "../common/little_endian.h"
#include "../common/text_parsing.h"
#include "../model/cao_reader.h"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <png.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace {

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

/** Opens `path` for binary reading and returns its size in bytes, after detail::requireRegularFile(): missing and
 * empty files, directories and anything but a regular file are InputErrors (a directory opens as a stream of
 * 2^63 - 1 bytes, on which PCL's header reader never returned, and a device such as /dev/zero never ends). */
std::uint64_t
openForReading(const std::string& path, std::ifstream& file)
{
  const std::uint64_t size =
      detail::requireRegularFile(path, {"depth image file", max_depth_file_bytes, "max_depth_file_bytes"});
  file.open(path, std::ios::binary);
  if (!file)
    throw InputError(path, 0, "cannot open the file for reading");
  return size;
}

/** Throws InputError when a header's image size is beyond the caps of depth_frame_io.h. */
void
requirePlausibleImageSize(const std::string& path, std::uint64_t width, std::uint64_t height, const std::string& what)
{
  if (width > max_depth_image_side_px || height > max_depth_image_side_px)
    throw InputError(path, 0,
                     "implausible " + what + " size " + std::to_string(width) + " x " + std::to_string(height) +
                         ": a side is above " + std::to_string(max_depth_image_side_px) +
                         " px (max_depth_image_side_px)");
  if (width * height > max_depth_image_pixels)
    throw InputError(path, 0,
                     "implausible " + what + " size " + std::to_string(width) + " x " + std::to_string(height) + " = " +
                         std::to_string(width * height) + " pixels, more than " +
                         std::to_string(max_depth_image_pixels) + " (max_depth_image_pixels)");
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
  const std::uint32_t height = detail::littleEndian32(&header[0]);
  const std::uint32_t width = detail::littleEndian32(&header[4]);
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
  requirePlausibleImageSize(path, width, height, "image");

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
  png_set_user_limits(handles.png, max_depth_image_side_px, max_depth_image_side_px);

  PngHeader header;
  if (!readPngHeader(handles.png, handles.info, &header))
    throw InputError(path, 0, std::string("corrupt PNG: ") + error_state.message);
  if (header.bit_depth != 16 || header.color_type != PNG_COLOR_TYPE_GRAY)
    throw InputError(path, 0,
                     "expected a 16-bit single-channel depth PNG, got " +
                         describePngKind(header.bit_depth, header.color_type));
  if (header.row_bytes != 2 * static_cast<png_size_t>(header.width))
    throw InputError(path, 0, "corrupt PNG: unexpected row size");
  requirePlausibleImageSize(path, header.width, header.height, "PNG");
  // The pixels are allocated from IHDR alone, so a 1 kB file claiming 32768 x 32768 would cost 2 GiB before libpng
  // finds the data missing. Deflate cannot compress better than 1032:1 (RFC 1951: a 258-byte match in at least 2
  // bits), so a file smaller than the image's sample bytes over 1032 cannot hold the image.
  constexpr std::uint64_t max_deflate_ratio = 1032;
  const std::uint64_t filtered_bytes = static_cast<std::uint64_t>(header.height) * header.row_bytes;
  if (static_cast<std::uint64_t>(bytes.size()) * max_deflate_ratio < filtered_bytes)
    throw InputError(path, 0,
                     "truncated or corrupt PNG: IHDR claims " + std::to_string(header.width) + " x " +
                         std::to_string(header.height) + " pixels, i.e. " + std::to_string(filtered_bytes) +
                         " bytes of image data, which the file's " + std::to_string(bytes.size()) +
                         " bytes cannot hold even at deflate's largest compression ratio (1032:1)");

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

/** What loadOrganizedPcd() needs of a PCD header. */
struct PcdHeader
{
  std::vector<std::string> field_names;
  std::uint64_t width = 0;
  std::uint64_t height = 0;
  std::string data;                  ///< ascii, binary or binary_compressed
  std::uint64_t data_begin = 0;      ///< byte offset of the data (the binary_compressed preamble included)
  int header_lines = 0;              ///< lines up to and including DATA (for ASCII line numbers)
  std::uint64_t point_bytes = 0;     ///< bytes per point (binary)
  std::uint64_t values_per_point = 0;///< values per point (ASCII)
  std::uint64_t z_offset_bytes = 0;  ///< z within a binary point
  std::uint64_t z_value_index = 0;   ///< z among an ASCII line's values
  std::uint64_t z_block_bytes = 0;   ///< start of the z values in decompressed binary_compressed data (field-major)
  std::uint64_t compressed_bytes = 0;
};

/** Parses and checks a PCD header and the size of the data it announces against the file, before the body is read
 * (readPcdBody()): a 200-byte file claiming 10000 x 10000 points would otherwise cost gigabytes, and a body shorter
 * than its header be read past its end. See loadOrganizedPcd() for the rules. */
PcdHeader
checkPcdHeader(const std::string& path, std::ifstream& file, std::uint64_t file_bytes)
{
  PcdHeader header;
  std::vector<std::uint64_t> sizes, counts;
  std::vector<std::string> types;
  std::uint64_t points = 0;
  bool have_points = false, have_width = false, have_height = false;
  std::string data;
  int line_number = 0;
  int size_line = 0;
  std::string line;
  // A header is a few hundred bytes; the limit keeps a binary file without line ends from being read as one line.
  constexpr std::size_t max_header_line_bytes = 1 << 16;
  const auto readUnsigned = [&](const std::string& token, std::uint64_t& value) {
    const char* const end = token.data() + token.size();
    const std::from_chars_result result = std::from_chars(token.data(), end, value);
    return result.ec == std::errc() && result.ptr == end;
  };
  while (data.empty()) {
    line.clear();
    char c = 0;
    bool got_line_end = false;
    while (file.get(c)) {
      if (c == '\n') {
        got_line_end = true;
        break;
      }
      if (line.size() >= max_header_line_bytes)
        throw InputError(path, line_number + 1, "malformed PCD header: a header line longer than 64 kB");
      line.push_back(c);
    }
    if (!got_line_end && line.empty())
      throw InputError(path, line_number, "malformed PCD header: the file ends before the DATA line");
    ++line_number;
    const std::vector<std::string> tokens = detail::splitWords(line);
    // PCL's header parser is not this one: with a blank or whitespace-only header line it reads the rest of the
    // file differently from what is checked here (and crashed on it), so such a header is refused.
    if (tokens.empty())
      throw InputError(path, line_number,
                       "malformed PCD header: a blank or whitespace-only line before the DATA line, which PCL's "
                       "reader does not parse like a well-formed header");
    if (tokens[0].front() == '#')
      continue;
    const std::string& key = tokens[0];
    const std::vector<std::string> values(tokens.begin() + 1, tokens.end());
    const auto one_unsigned = [&](std::uint64_t& value) {
      if (values.size() != 1 || !readUnsigned(values[0], value))
        throw InputError(path, line_number,
                         "malformed PCD header: " + key + " must be one non-negative integer, got " +
                             detail::quoteForMessage(line));
    };
    if (key == "VERSION" || key == "VIEWPOINT") {
      continue; // not needed for a depth frame, and PCL checks them itself
    } else if (key == "FIELDS" || key == "COLUMNS") {
      header.field_names = values;
    } else if (key == "SIZE") {
      size_line = line_number;
      for (const std::string& value : values) {
        std::uint64_t size = 0;
        if (!readUnsigned(value, size) || (size != 1 && size != 2 && size != 4 && size != 8))
          throw InputError(path, line_number,
                           "malformed PCD header: field size " + detail::quoteForMessage(value) +
                               " is not 1, 2, 4 or 8 bytes");
        sizes.push_back(size);
      }
    } else if (key == "TYPE") {
      for (const std::string& value : values) {
        if (value != "I" && value != "U" && value != "F")
          throw InputError(path, line_number,
                           "malformed PCD header: field type " + detail::quoteForMessage(value) +
                               " is not I, U or F");
        types.push_back(value);
      }
    } else if (key == "COUNT") {
      for (const std::string& value : values) {
        std::uint64_t count = 0;
        if (!readUnsigned(value, count) || count < 1 || count > max_pcd_field_count)
          throw InputError(path, line_number,
                           "malformed PCD header: field count " + detail::quoteForMessage(value) +
                               " is not an integer from 1 to " + std::to_string(max_pcd_field_count) +
                               " (max_pcd_field_count)");
        counts.push_back(count);
      }
    } else if (key == "WIDTH") {
      one_unsigned(header.width);
      have_width = true;
    } else if (key == "HEIGHT") {
      one_unsigned(header.height);
      have_height = true;
    } else if (key == "POINTS") {
      one_unsigned(points);
      have_points = true;
    } else if (key == "DATA") {
      if (values.size() != 1 || (values[0] != "ascii" && values[0] != "binary" && values[0] != "binary_compressed"))
        throw InputError(path, line_number,
                         "malformed PCD header: DATA must be ascii, binary or binary_compressed, got " +
                             detail::quoteForMessage(line));
      data = values[0];
    } else {
      throw InputError(path, line_number, "malformed PCD header: unknown line " + detail::quoteForMessage(line));
    }
  }
  const std::size_t fields = header.field_names.size();
  if (fields == 0)
    throw InputError(path, line_number, "malformed PCD header: no FIELDS line before DATA");
  if (counts.empty())
    counts.assign(fields, 1); // COUNT is optional; PCL takes 1 for each field
  if (sizes.size() != fields || types.size() != fields || counts.size() != fields)
    throw InputError(path, size_line > 0 ? size_line : line_number,
                     "malformed PCD header: " + std::to_string(fields) + " FIELDS but " +
                         std::to_string(sizes.size()) + " SIZE, " + std::to_string(types.size()) + " TYPE and " +
                         std::to_string(counts.size()) + " COUNT entries");
  if (!have_width || !have_height)
    throw InputError(path, line_number, "malformed PCD header: no WIDTH and HEIGHT lines before DATA");
  const auto hasField = [&header](const std::string& name) {
    return std::find(header.field_names.begin(), header.field_names.end(), name) != header.field_names.end();
  };
  if (!hasField("x") || !hasField("y") || !hasField("z"))
    throw InputError(path, 0, "the PCD has no x, y, z fields");
  if (header.height <= 1)
    throw InputError(path, 0,
                     "the point cloud is unorganized (width " + std::to_string(header.width) + ", height " +
                         std::to_string(header.height) + "); a depth frame needs an organized cloud, height > 1");
  requirePlausibleImageSize(path, header.width, header.height, "organized cloud");
  const std::uint64_t cloud_points = header.width * header.height;
  if (have_points && points != cloud_points)
    throw InputError(path, 0,
                     "malformed PCD header: WIDTH x HEIGHT = " + std::to_string(header.width) + " x " +
                         std::to_string(header.height) + " = " + std::to_string(cloud_points) +
                         " points, but POINTS says " + std::to_string(points));

  std::uint64_t point_bytes = 0, values_per_point = 0;
  for (std::size_t i = 0; i < fields; ++i) {
    if (header.field_names[i] == "z") {
      // The depth is z: a 32-bit float, as PCL's point types hold it (other layouts PCL would not map onto z).
      if (types[i] != "F" || sizes[i] != 4 || counts[i] != 1)
        throw InputError(path, size_line > 0 ? size_line : line_number,
                         "the PCD's z field is TYPE " + types[i] + " SIZE " + std::to_string(sizes[i]) + " COUNT " +
                             std::to_string(counts[i]) + "; a depth frame needs a 32-bit float z (F 4 1)");
      header.z_offset_bytes = point_bytes;
      header.z_value_index = values_per_point;
      header.z_block_bytes = header.width * header.height * point_bytes;
    }
    point_bytes += sizes[i] * counts[i];
    values_per_point += counts[i];
  }
  header.point_bytes = point_bytes;
  header.values_per_point = values_per_point;
  header.data = data;
  header.header_lines = line_number;
  const std::streamoff data_begin = file.tellg();
  if (data_begin < 0)
    throw InputError(path, 0, "the PCD data cannot be located");
  const std::uint64_t data_bytes = file_bytes - static_cast<std::uint64_t>(data_begin);
  header.data_begin = static_cast<std::uint64_t>(data_begin);
  const std::string claim = std::to_string(header.width) + " x " + std::to_string(header.height) + " points of " +
                            std::to_string(point_bytes) + " bytes";
  if (data == "binary") {
    const std::uint64_t needed_bytes = cloud_points * point_bytes;
    if (data_bytes < needed_bytes)
      throw InputError(path, 0,
                       "truncated PCD: the header announces " + claim + ", i.e. " + std::to_string(needed_bytes) +
                           " bytes of binary data, but the file holds " + std::to_string(data_bytes) +
                           " after the header");
  } else if (data == "binary_compressed") {
    std::array<unsigned char, 8> preamble{};
    if (data_bytes < preamble.size() || !file.read(reinterpret_cast<char*>(preamble.data()), 8))
      throw InputError(path, 0, "truncated PCD: binary_compressed data without its 8-byte size preamble");
    const std::uint64_t compressed_bytes = detail::littleEndian32(&preamble[0]);
    const std::uint64_t uncompressed_bytes = detail::littleEndian32(&preamble[4]);
    if (uncompressed_bytes != cloud_points * point_bytes)
      throw InputError(path, 0,
                       "corrupt PCD: the header announces " + claim + ", i.e. " +
                           std::to_string(cloud_points * point_bytes) +
                           " bytes uncompressed, but the compressed data says it holds " +
                           std::to_string(uncompressed_bytes));
    header.compressed_bytes = compressed_bytes;
    if (data_bytes - preamble.size() < compressed_bytes)
      throw InputError(path, 0,
                       "truncated PCD: the compressed data announces " + std::to_string(compressed_bytes) +
                           " bytes, but the file holds " + std::to_string(data_bytes - preamble.size()) +
                           " after the header");
  } else {
    // Each value takes at least one character and one separator (space or line end), the very last value none.
    const std::uint64_t needed_bytes = 2 * cloud_points * values_per_point - 1;
    if (data_bytes < needed_bytes)
      throw InputError(path, 0,
                       "truncated PCD: the header announces " + std::to_string(header.width) + " x " +
                           std::to_string(header.height) + " points of " + std::to_string(values_per_point) +
                           " values, which take at least " + std::to_string(needed_bytes) +
                           " bytes of ASCII data, but the file holds " + std::to_string(data_bytes) +
                           " after the header");
  }
  return header;
}

} // namespace

namespace {

/** Decompresses LZF (liblzf's format, which PCL writes binary_compressed data in) into exactly `out_size` bytes,
 * checking every literal run and back reference against both buffers. */
bool
lzfDecompress(const unsigned char* in, std::size_t in_size, unsigned char* out, std::size_t out_size,
              std::string& problem)
{
  std::size_t ip = 0, op = 0;
  while (ip < in_size) {
    const unsigned control = in[ip++];
    if (control < 32) { // a literal run of control + 1 bytes
      const std::size_t run = control + 1;
      if (run > in_size - ip || run > out_size - op) {
        problem = "holds a literal run past the end of the " + std::string(run > in_size - ip ? "compressed" : "announced") +
                  " data";
        return false;
      }
      std::memcpy(out + op, in + ip, run);
      ip += run;
      op += run;
      continue;
    }
    std::size_t length = control >> 5; // a back reference: length - 2, distance - 1 in 13 bits
    if (length == 7) {
      if (ip >= in_size) {
        problem = "holds a back reference cut off by the end of the data";
        return false;
      }
      length += in[ip++];
    }
    if (ip >= in_size) {
      problem = "holds a back reference cut off by the end of the data";
      return false;
    }
    const std::size_t distance = ((control & 0x1F) << 8) + in[ip++] + 1;
    length += 2;
    if (distance > op || length > out_size - op) {
      problem = distance > op ? "holds a back reference to before the start of the data"
                              : "holds a back reference past the end of the announced data";
      return false;
    }
    for (std::size_t k = 0; k < length; ++k, ++op)
      out[op] = out[op - distance];
  }
  if (op != out_size) {
    problem = "decompresses to " + std::to_string(op) + " bytes, not the " + std::to_string(out_size) + " announced";
    return false;
  }
  return true;
}

/** Reads the z values of a PCD body whose header checkPcdHeader() has checked, from the stream it read the header
 * from. Our own reader rather than PCL's:
 * PCL 1.13's PCDReader corrupted its own heap on bodies that pass every header check (fuzzing, docs/RELIABILITY.md),
 * and a depth frame needs one field of it. */
DepthFrame
readPcdBody(const std::string& path, std::ifstream& file, const PcdHeader& header)
{
  file.clear(); // the header check may have read to the end of a short file
  const std::uint64_t points = header.width * header.height;
  DepthFrame frame(static_cast<int>(header.width), static_cast<int>(header.height));
  const auto store = [&frame](std::uint64_t i, float z) {
    if (std::isfinite(z) && z > 0.0f)
      frame.depth_m[static_cast<std::size_t>(i)] = z;
  };
  file.seekg(static_cast<std::streamoff>(header.data_begin));
  if (header.data == "binary") {
    // Row by row: point (u, v) at (v * width + u) * point_bytes, z at z_offset_bytes in it.
    std::vector<unsigned char> row(static_cast<std::size_t>(header.width * header.point_bytes));
    for (std::uint64_t v = 0; v < header.height; ++v) {
      if (!file.read(reinterpret_cast<char*>(row.data()), static_cast<std::streamsize>(row.size())))
        throw InputError(path, 0, "truncated PCD: the binary data ends in row " + std::to_string(v));
      for (std::uint64_t u = 0; u < header.width; ++u) {
        float z = 0.0f;
        std::memcpy(&z, row.data() + u * header.point_bytes + header.z_offset_bytes, sizeof(z));
        store(v * header.width + u, z);
      }
    }
    return frame;
  }
  if (header.data == "binary_compressed") {
    // LZF of the field-major layout: all x, then all y, then all z, ... (PCL's writer).
    const std::uint64_t uncompressed_bytes = points * header.point_bytes;
    // LZF expands at most about 88 times (a 3-byte back reference yields 264 bytes): a larger claim is corrupt, and
    // refusing it keeps a small file from allocating gigabytes.
    if (uncompressed_bytes > 100 * header.compressed_bytes + 64)
      throw InputError(path, 0,
                       "corrupt PCD: " + std::to_string(header.compressed_bytes) + " bytes of LZF data cannot hold " +
                           std::to_string(uncompressed_bytes) + " bytes");
    std::vector<unsigned char> compressed(static_cast<std::size_t>(header.compressed_bytes));
    file.seekg(static_cast<std::streamoff>(header.data_begin + 8));
    if (!file.read(reinterpret_cast<char*>(compressed.data()), static_cast<std::streamsize>(compressed.size())))
      throw InputError(path, 0, "truncated PCD: the compressed data ends early");
    const std::unique_ptr<unsigned char[]> decompressed(new unsigned char[uncompressed_bytes]);
    std::string problem;
    if (!lzfDecompress(compressed.data(), compressed.size(), decompressed.get(),
                       static_cast<std::size_t>(uncompressed_bytes), problem))
      throw InputError(path, 0, "corrupt PCD: the binary_compressed data " + problem);
    for (std::uint64_t i = 0; i < points; ++i) {
      float z = 0.0f;
      std::memcpy(&z, decompressed.get() + header.z_block_bytes + i * sizeof(float), sizeof(z));
      store(i, z);
    }
    return frame;
  }
  // ASCII: one point per line, FIELDS x COUNT numbers each ("nan" allowed); blank lines skipped.
  const std::size_t max_line_bytes = static_cast<std::size_t>(header.values_per_point) * 64 + 1024;
  int line_number = header.header_lines;
  std::uint64_t point = 0;
  std::string line;
  for (;;) {
    line.clear();
    char c = 0;
    bool got_any = false;
    while (file.get(c)) {
      got_any = true;
      if (c == '\n')
        break;
      if (line.size() >= max_line_bytes)
        throw InputError(path, line_number + 1,
                         "malformed PCD data: a line longer than " + std::to_string(max_line_bytes) +
                             " bytes for a point of " + std::to_string(header.values_per_point) + " values");
      line.push_back(c);
    }
    if (!got_any)
      break;
    ++line_number;
    const std::vector<std::string> values = detail::splitWords(line);
    if (values.empty())
      continue;
    if (point == points)
      throw InputError(path, line_number,
                       "malformed PCD data: more points than WIDTH x HEIGHT = " + std::to_string(points));
    if (values.size() != header.values_per_point)
      throw InputError(path, line_number,
                       "malformed PCD data: a point of " + std::to_string(values.size()) + " values, not the " +
                           std::to_string(header.values_per_point) + " the FIELDS and COUNT lines announce");
    for (std::size_t k = 0; k < values.size(); ++k) {
      double value = 0.0;
      const bool nan = values[k] == "nan" || values[k] == "NaN" || values[k] == "NAN";
      if (!nan && !detail::parseFiniteDouble(values[k], value))
        throw InputError(path, line_number,
                         "malformed PCD data: " + detail::quoteForMessage(values[k]) + " is not a number");
      if (k == header.z_value_index)
        store(point, nan ? std::numeric_limits<float>::quiet_NaN() : static_cast<float>(value));
    }
    ++point;
  }
  if (point != points)
    throw InputError(path, line_number,
                     "truncated PCD: the ASCII data holds " + std::to_string(point) + " of the " +
                         std::to_string(points) + " points WIDTH x HEIGHT announce");
  return frame;
}

} // namespace

DepthFrame
loadOrganizedPcd(const std::string& path)
{
  std::ifstream file;
  const std::uint64_t file_bytes = openForReading(path, file);
  const PcdHeader header = checkPcdHeader(path, file, file_bytes);
  return readPcdBody(path, file, header);
}

namespace {

/** Writes `cloud` as a binary PCD (v0.7) with the fields packed point after point, in the layout PCL's
 * savePCDFileBinary() writes and every PCD reader reads: x y z as 32-bit floats, then, with `rgba`, one unsigned 32-bit
 * colour. Written by the library itself so that the io component does not need pcl_io (which links VTK). */
void
writeBinaryPcd(const std::string& path, const pcl::PointCloud<pcl::PointXYZ>& cloud, bool rgba)
{
  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file)
    throw std::runtime_error("saveOrganizedPcd: cannot write " + path + ": " + std::strerror(errno));
  file << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
       << (rgba ? "FIELDS x y z rgba\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
                : "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n")
       << "WIDTH " << cloud.width << "\nHEIGHT " << cloud.height << "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS "
       << cloud.size() << "\nDATA binary\n";
  const std::size_t point_bytes = rgba ? 16 : 12;
  std::vector<char> data(cloud.size() * point_bytes);
  const std::uint32_t grey = 0xFF808080u; // opaque mid-grey
  char* out = data.data();
  for (const pcl::PointXYZ& point : cloud) {
    std::memcpy(out, point.data, 12);
    if (rgba)
      std::memcpy(out + 12, &grey, 4);
    out += point_bytes;
  }
  file.write(data.data(), static_cast<std::streamsize>(data.size()));
  file.close();
  if (!file)
    throw std::runtime_error("saveOrganizedPcd: cannot write " + path + " (write failed)");
}

} // namespace

void
saveOrganizedPcd(const std::string& path, const DepthFrame& frame, const CameraIntrinsics& intrinsics,
                 PcdPointType point_type)
{
  requireNonEmpty(frame, "saveOrganizedPcd");
  pcl::PointCloud<pcl::PointXYZ> cloud; // throws std::invalid_argument when the sizes differ
  depthFrameToPointCloud(frame, intrinsics, cloud);
  writeBinaryPcd(path, cloud, point_type == PcdPointType::xyzrgba);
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
