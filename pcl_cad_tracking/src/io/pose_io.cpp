#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/io/pose_io.h>

#include "../common/file_checks.h"
#include "../common/text_parsing.h"

#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace pcl {
namespace cad_tracking {

namespace {

std::string
numberText(double value)
{
  std::ostringstream text;
  text << std::setprecision(6) << value;
  return text.str();
}

/** Why `translation_m` is beyond max_pose_translation_m, or an empty string when it is within. */
std::string
translationProblem(const Eigen::Vector3d& translation_m)
{
  const double length_m = translation_m.stableNorm(); // norm() would overflow to infinity from 1e155 m on
  if (length_m <= max_pose_translation_m)
    return {};
  return "the translation (" + numberText(translation_m.x()) + ", " + numberText(translation_m.y()) + ", " +
         numberText(translation_m.z()) + ") is " + numberText(length_m) + " m long, more than " +
         numberText(max_pose_translation_m) + " m (max_pose_translation_m)";
}

/** Why `matrix` is not a rigid transform, or an empty string when it is one. */
std::string
rigidTransformProblem(const Eigen::Matrix4d& matrix)
{
  if (!matrix.allFinite())
    return "the matrix has non-finite entries";
  if (std::abs(matrix(3, 0)) > 1e-9 || std::abs(matrix(3, 1)) > 1e-9 || std::abs(matrix(3, 2)) > 1e-9 ||
      std::abs(matrix(3, 3) - 1.0) > 1e-9)
    return "the last row must be 0 0 0 1";
  const Eigen::Matrix3d rotation = matrix.topLeftCorner<3, 3>();
  const double orthonormality_error = (rotation * rotation.transpose() - Eigen::Matrix3d::Identity()).norm();
  if (orthonormality_error > 1e-4 || rotation.determinant() < 0.0) {
    std::ostringstream text;
    text << "the rotation part is not a rotation (|R R^T - I| = " << orthonormality_error
         << ", det = " << rotation.determinant() << ")";
    return text.str();
  }
  return translationProblem(matrix.topRightCorner<3, 1>());
}

/** Re-orthonormalizes a rotation read with limited decimals, so that composing many poses stays rigid. */
Eigen::Isometry3d
toIsometry(const Eigen::Matrix4d& matrix)
{
  Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
  transform.linear() =
      Eigen::Quaterniond(Eigen::Matrix3d(matrix.topLeftCorner<3, 3>())).normalized().toRotationMatrix();
  transform.translation() = matrix.topRightCorner<3, 1>();
  return transform;
}

} // namespace

Eigen::Isometry3d
loadPoseMatrixText(const std::string& path)
{
  // Empty files get this reader's own message below, which says what was expected.
  std::istringstream file(
      detail::readRegularFile(path, {"pose file", max_pose_file_bytes, "max_pose_file_bytes", true}));
  std::vector<double> values;
  std::string line;
  int line_number = 0;
  int last_number_line = 0;
  while (std::getline(file, line)) {
    ++line_number;
    const std::size_t comment = line.find('#');
    if (comment != std::string::npos)
      line.erase(comment);
    std::istringstream tokens(line);
    std::string token;
    while (tokens >> token) {
      double value = 0.0;
      if (!detail::parseFiniteDouble(token, value))
        throw InputError(path, line_number, "'" + token + "' is not a finite number");
      if (values.size() == 16)
        throw InputError(path, line_number, "more than 16 numbers; expected one 4x4 matrix");
      values.push_back(value);
      last_number_line = line_number;
    }
  }
  if (values.empty())
    throw InputError(path, 0, "the pose file is empty; expected a 4x4 matrix");
  if (values.size() != 16)
    throw InputError(path, last_number_line,
                     "found " + std::to_string(values.size()) + " numbers; expected 16 (a 4x4 matrix)");
  Eigen::Matrix4d matrix;
  for (int i = 0; i < 16; ++i)
    matrix(i / 4, i % 4) = values[static_cast<std::size_t>(i)];
  const std::string problem = rigidTransformProblem(matrix);
  if (!problem.empty())
    throw InputError(path, 0, problem);
  return toIsometry(matrix);
}

void
savePoseMatrixText(const std::string& path, const Eigen::Isometry3d& transform)
{
  std::ofstream file(path);
  if (!file)
    throw std::runtime_error(path + ": cannot open for writing");
  file << std::setprecision(17);
  for (int r = 0; r < 4; ++r)
    file << transform.matrix()(r, 0) << ' ' << transform.matrix()(r, 1) << ' ' << transform.matrix()(r, 2) << ' '
         << transform.matrix()(r, 3) << '\n';
  if (!file)
    throw std::runtime_error(path + ": write failed");
}

Eigen::Isometry3d
parsePoseText(const std::string& text, const std::string& what)
{
  const std::vector<double> values = detail::parseNumberList(text, what);
  if (values.size() == 6) {
    const Eigen::Vector3d translation(values[0], values[1], values[2]);
    const std::string translation_problem = translationProblem(translation);
    if (!translation_problem.empty())
      throw std::invalid_argument(what + ": " + translation_problem);
    const Eigen::Vector3d rotation_vector(values[3], values[4], values[5]);
    // stableNorm(): norm() of (1e300, 0, 0) is infinite, and the rotation built from it all NaN.
    const double angle = rotation_vector.stableNorm();
    if (angle > max_rotation_vector_rad)
      throw std::invalid_argument(what + ": the rotation vector (" + numberText(values[3]) + ", " +
                                  numberText(values[4]) + ", " + numberText(values[5]) + ") is " +
                                  numberText(angle) + " rad long, more than " + numberText(max_rotation_vector_rad) +
                                  " rad (max_rotation_vector_rad); give the angle modulo 2 pi");
    Eigen::Isometry3d transform = Eigen::Isometry3d::Identity();
    if (angle > 0.0)
      transform.linear() = Eigen::AngleAxisd(angle, rotation_vector / angle).toRotationMatrix();
    transform.translation() = translation;
    return transform;
  }
  if (values.size() != 16)
    throw std::invalid_argument(what + ": expected 16 numbers (4x4 row-major) or 6 (tx,ty,tz,rx,ry,rz), got " +
                                std::to_string(values.size()));
  Eigen::Matrix4d matrix;
  for (int i = 0; i < 16; ++i)
    matrix(i / 4, i % 4) = values[static_cast<std::size_t>(i)];
  const std::string problem = rigidTransformProblem(matrix);
  if (!problem.empty())
    throw std::invalid_argument(what + ": " + problem);
  return toIsometry(matrix);
}

} // namespace cad_tracking
} // namespace pcl
