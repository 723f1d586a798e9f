#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>

#include <cstdint>
#include <string>

namespace pcl {
namespace cad_tracking {

// Caps of the depth-frame readers. A file's header says how much to allocate; these bound what a lying or corrupt
// header can make a reader allocate, and each is checked before anything of that size is allocated. Every depth sensor
// we know of stays far below them (the largest, 4K time-of-flight and stereo rigs, give 3840 x 2160 = 8.3 Mpx).

/** \brief Largest image width or height any depth reader accepts, in pixels. */
constexpr std::uint32_t max_depth_image_side_px = 1u << 15; // 32768

/** \brief Largest width x height any depth reader accepts: 2^25 = 33.5 Mpx (e.g. 8192 x 4096), whose DepthFrame takes
 * 128 MiB as float; 4 times the largest sensor frame above. */
constexpr std::uint64_t max_depth_image_pixels = std::uint64_t{1} << 25;

/** \brief Largest depth file any reader opens, in bytes (1 GiB). An ASCII PCD of max_depth_image_pixels XYZ points is
 * about this size; binary and PNG files of that many pixels are much smaller. */
constexpr std::uint64_t max_depth_file_bytes = std::uint64_t{1} << 30;

/** \brief Largest COUNT of one PCD field, in values. PCL's own multi-value fields are far smaller (FPFH: 33, VFH: 308);
 * the cap keeps a corrupt COUNT from sizing a point in gigabytes. */
constexpr std::uint64_t max_pcd_field_count = 4096;

/** \brief Reads a raw depth image as ViSP's model-based-tracker datasets store it (mbt-depth `Depth_*.bin`,
 * `depth_image_*.bin`).
 *
 * Layout: uint32 little-endian height, uint32 little-endian width, then height * width uint16 little-endian raw
 * depth values, row-major with v = 0 at the top. Raw 0 means no measurement and becomes NaN; any other raw value r
 * becomes r * depth_scale_m_per_unit metres.
 * \param[in] path the .bin file
 * \param[in] depth_scale_m_per_unit metres per raw unit, e.g. 1 / 32767.5 = 0.000030518 for ViSP's Castle-simu
 *            sequence, 0.000124986647 for its castel sequence
 * \throws InputError naming the file: missing, empty, a directory or not a regular file (a device such as
 *         /dev/zero, a pipe), larger than max_depth_file_bytes, shorter than its header claims (truncated) or longer
 *         (trailing bytes), a header with a zero side, a side above max_depth_image_side_px or more pixels than
 *         max_depth_image_pixels; the message gives the expected and actual byte counts. The header is checked
 *         against the file size before anything is allocated.
 * \throws std::invalid_argument when depth_scale_m_per_unit is not positive and finite */
DepthFrame loadVispDepthBin(const std::string& path, double depth_scale_m_per_unit);

/** \brief Writes `frame` in the layout loadVispDepthBin() reads.
 *
 * Raw value = depth_m / depth_scale_m_per_unit rounded to nearest; NaN, non-positive depths and depths beyond
 * 65535 units are written as 0 (missing), so a round trip is exact to half a unit.
 * \throws std::invalid_argument for a bad scale or an empty frame
 * \throws std::runtime_error when the file cannot be written */
void saveVispDepthBin(const std::string& path, const DepthFrame& frame, double depth_scale_m_per_unit);

/** \brief Reads a 16-bit single-channel PNG depth image (TUM RGB-D, many RGB-D drivers).
 *
 * Raw 0 means no measurement and becomes NaN; any other raw value r becomes r / units_per_metre metres. PNG rows
 * are stored top row first, as in DepthFrame. Decoding uses libpng directly so that every failure, including a
 * truncated or corrupt file, becomes an InputError with libpng's reason and nothing is printed.
 * \param[in] path the .png file
 * \param[in] units_per_metre raw units per metre: 5000 for TUM RGB-D, 1000 for most sensors (millimetres)
 * \throws InputError naming the file: missing, empty, a directory or not a regular file, larger than
 *         max_depth_file_bytes, not a PNG, not 16-bit single-channel ("expected a 16-bit single-channel depth PNG,
 *         got 8-bit RGB"), truncated or corrupt, or an IHDR size beyond max_depth_image_side_px /
 *         max_depth_image_pixels or beyond what the file's bytes can hold at deflate's largest compression ratio
 *         (1032:1); the size checks come before the pixels are allocated
 * \throws std::invalid_argument when units_per_metre is not positive and finite */
DepthFrame loadDepthPng(const std::string& path, double units_per_metre);

/** \brief Writes `frame` as a 16-bit grayscale PNG: raw = depth_m * units_per_metre rounded to nearest; NaN,
 * non-positive depths and depths beyond 65535 units are written as 0 (missing).
 * \param[in] zlib_level zlib's compression level 0-9, or -1 for libpng's default (6), which gives the smaller
 *            files; 1 encodes about three times faster for files about a fifth larger (docs/PERFORMANCE.md), which
 *            is why sequence generation uses it
 * \throws std::invalid_argument for a bad units_per_metre or zlib level, or an empty frame
 * \throws std::runtime_error when the file cannot be written */
void saveDepthPng(const std::string& path, const DepthFrame& frame, double units_per_metre, int zlib_level = -1);

/** \brief Reads the z of an organized PCD point cloud (height > 1) of PointXYZ or PointXYZRGBA as a depth image.
 *
 * The cloud must be in the camera frame (z forward), one point per pixel, row-major: point (u, v) of the cloud is
 * pixel (u, v). Its z in metres becomes the depth; non-finite and non-positive z become NaN (organized clouds from
 * drivers mark missing points either way). Any other fields (rgb, rgba, normals, ...) are skipped.
 * The file is read by the library itself, not by pcl::PCDReader, which crashes, hangs or corrupts its heap on some
 * corrupt files (docs/RELIABILITY.md); the format is PCL's (ascii, binary and LZF binary_compressed data, as PCL
 * writes them), and the header is checked before the body is read: WIDTH x HEIGHT must equal POINTS and stay within
 * max_depth_image_side_px and max_depth_image_pixels; SIZE, TYPE and COUNT must describe every field (COUNT at most
 * max_pcd_field_count); z must be a 32-bit float (TYPE F, SIZE 4, COUNT 1); the data must fit the file: binary data
 * needs POINTS x (bytes per point) bytes, ASCII data one line of FIELDS x COUNT numbers ("nan" allowed) per point,
 * and binary_compressed data the compressed size its 8-byte preamble names, which must announce exactly
 * POINTS x (bytes per point) bytes uncompressed, no more than LZF can expand it to, and decompress to exactly that.
 * \throws InputError naming the file (and the header line where one applies): missing, empty, a directory or not a
 *         regular file, larger than max_depth_file_bytes, malformed or truncated PCD, no x / y / z fields, sizes
 *         beyond the caps above, or an unorganized cloud (height 1) */
DepthFrame loadOrganizedPcd(const std::string& path);

/** \brief Point type saveOrganizedPcd() writes. */
enum class PcdPointType {
  xyz,    ///< pcl::PointXYZ
  xyzrgba ///< pcl::PointXYZRGBA, colour opaque mid-grey
};

/** \brief Writes `frame` as an organized binary PCD in the camera frame: pixel (u, v) with depth z becomes the point
 * ((u - cx) / fx z, (v - cy) / fy z, z) in metres (distortion ignored); missing pixels become NaN points.
 * \param[in] intrinsics intrinsics of the frame; their width and height must match the frame's
 * \throws std::invalid_argument when the sizes differ or the frame is empty
 * \throws std::runtime_error when the file cannot be written */
void saveOrganizedPcd(const std::string& path, const DepthFrame& frame, const CameraIntrinsics& intrinsics,
                      PcdPointType point_type = PcdPointType::xyz);

/** \brief Reads a depth frame, choosing the format by extension (case-insensitive). What `scale_or_units` means
 * depends on the format, following each format's usual convention:
 * - `.bin` (ViSP): metres per raw unit, passed to loadVispDepthBin();
 * - `.png`: raw units per metre, passed to loadDepthPng() (5000 for TUM RGB-D, 1000 for millimetres);
 * - `.pcd`: ignored, the points are in metres already (loadOrganizedPcd()).
 * \throws InputError for an unknown extension and for everything the format's loader rejects */
DepthFrame loadDepthFrame(const std::string& path, double scale_or_units);

} // namespace cad_tracking
} // namespace pcl
