#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief The longest translation a pose read or parsed here may have, metres. Every scene this library tracks is
 * within metres of the camera; a pose a thousand kilometres away is a typo or hostile, and far larger ones overflow
 * the squares of the evaluation (a 1e300 m translation ended pcl_cad_track's run in its summary). */
constexpr double max_pose_translation_m = 1e6;

/** \brief The longest rotation vector (axis times angle) parsePoseText() accepts, radians: any rotation needs at most
 * pi; beyond 1000 rad the angle keeps fewer than 13 correct decimals, and 1e300 rad none. */
constexpr double max_rotation_vector_rad = 1e3;

/** \brief The most bytes a pose file (loadPoseMatrixText()) may have, 1 MiB: a 4x4 matrix in text is about 300
 * bytes, with comments a few kB. The file is read whole before it is parsed, and a larger one is a wrong path (a
 * link to /dev/zero used to be read until 16.8 GB were allocated). */
constexpr std::uint64_t max_pose_file_bytes = std::uint64_t{1} << 20;

/** \brief Reads a rigid transform written as a 4x4 matrix, row by row, whitespace separated (ViSP's
 * `vpHomogeneousMatrix` text form, used by the mbt-depth datasets' CameraPose files). Comments after `#` are ignored.
 * \throws InputError naming the file and line if there are not 16 numbers, one is not a finite number, the last row
 * is not (0 0 0 1), the rotation part is not orthonormal within 1e-4 (which would make every later pose silently
 * wrong), or the translation is longer than max_pose_translation_m; and before reading, when the file is not a
 * regular file (a FIFO, a device) or is larger than max_pose_file_bytes. */
Eigen::Isometry3d loadPoseMatrixText(const std::string& path);

/** \brief Writes a rigid transform in the form loadPoseMatrixText() reads, with 17 significant digits. */
void savePoseMatrixText(const std::string& path, const Eigen::Isometry3d& transform);

/** \brief Parses 16 numbers (row-major 4x4, separated by commas and/or spaces) or 6 numbers
 * "tx,ty,tz,rx,ry,rz" (translation in metres, axis-angle rotation vector in radians, ViSP's and OpenCV's form).
 * The 16 numbers are checked as loadPoseMatrixText() checks a file's; every number must be finite, the translation at
 * most max_pose_translation_m long and a rotation vector at most max_rotation_vector_rad.
 * \param[in] what names the source of the text in error messages (e.g. "--pose")
 * \throws std::invalid_argument naming `what` otherwise. */
Eigen::Isometry3d parsePoseText(const std::string& text, const std::string& what);

} // namespace cad_tracking
} // namespace pcl
