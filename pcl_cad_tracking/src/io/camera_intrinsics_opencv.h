#pragma once

// Private to the OpenCV FileStorage readers (camera_intrinsics_opencv*.cpp): the keys OpenCV's calibration samples
// write, and the structure the YAML / JSON and XML readers both fill.

#include "camera_intrinsics_reading.h"

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

struct OpenCvKeys
{
  const char* camera_matrix;
  const char* distortion;
};

/** The names OpenCV's samples give K and its distortion, across versions (see loadOpenCvCameraFile()). */
constexpr std::array<OpenCvKeys, 4> opencv_key_pairs = {{{"camera_matrix", "distortion_coefficients"},
                                                         {"cameraMatrix", "distCoeffs"},
                                                         {"Camera_Matrix", "Distortion_Coefficients"},
                                                         {"M1", "D1"}}};

constexpr std::array<std::pair<const char*, const char*>, 2> opencv_size_keys = {
    {{"image_width", "image_height"}, {"image_Width", "image_Height"}}};

struct OpenCvMatrix
{
  std::string key;
  int rows = 0;
  int cols = 0;
  std::vector<double> values;
  int line = 0;
};

struct OpenCvCalibration
{
  OpenCvMatrix camera_matrix;
  OpenCvMatrix distortion;
  int width = 0; ///< 0 when the file has no size
  int height = 0;
  bool fisheye = false;
  int fisheye_line = 0;
};

template <typename Has>
const OpenCvKeys&
chooseOpenCvKeys(const std::string& path, Has has)
{
  const OpenCvKeys* chosen = nullptr;
  std::string found;
  int count = 0;
  for (const OpenCvKeys& keys : opencv_key_pairs)
    if (has(keys.camera_matrix)) {
      found += (found.empty() ? "'" : ", '") + std::string(keys.camera_matrix) + "'";
      ++count;
      if (chosen == nullptr)
        chosen = &keys;
    }
  if (chosen == nullptr)
    throw InputError(path, 0,
                     "no camera matrix: expected one of 'camera_matrix', 'cameraMatrix', 'Camera_Matrix' or 'M1' "
                     "(with 'distortion_coefficients', 'distCoeffs', 'Distortion_Coefficients' or 'D1')");
  if (count > 1)
    throw InputError(path, 0, "several camera matrices (" + found + "); the file must describe one camera");
  return *chosen;
}

/** The intrinsics a FileStorage file describes, its size checked against the one asked for (0 = any). */
CameraIntrinsics intrinsicsFromOpenCv(const std::string& path, const OpenCvCalibration& calibration, int width,
                                      int height);

} // namespace intrinsics_io
} // namespace detail
} // namespace cad_tracking
} // namespace pcl
