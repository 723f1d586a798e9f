#pragma once

// Private to the RealSense readers (camera_intrinsics_realsense*.cpp): librealsense's distortion models, which the
// text rs-enumerate-devices prints and the JSON layouts share.

#include "camera_intrinsics_reading.h"

#include <optional>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {
namespace intrinsics_io {

/** rs2_distortion, in librealsense's order (include/librealsense2/h/rs_types.h). */
enum class RealSenseModel {
  none,
  modified_brown_conrady,
  inverse_brown_conrady,
  ftheta,
  brown_conrady,
  kannala_brandt4
};

/** rs2_distortion_to_string()'s names. */
const char* realSenseModelName(RealSenseModel model);

/** The rs2_distortion of an integer; none outside 0..5. */
std::optional<RealSenseModel> realSenseModelFromInteger(int value);

/** Accepts rs2_distortion_to_string()'s names ("Inverse Brown Conrady"), pyrealsense2's enum names
 * ("distortion.inverse_brown_conrady") and realdds' ("inverse-brown"). */
std::optional<RealSenseModel> realSenseModelFromName(const std::string& name);

/** The distortion of `model` with librealsense's five coefficients, where it is BrownConradyDistortion exactly;
 * otherwise an InputError naming the model. */
BrownConradyDistortion realSenseDistortion(const std::string& path, int line, RealSenseModel model,
                                           const std::vector<double>& coeffs);

} // namespace intrinsics_io
} // namespace detail
} // namespace cad_tracking
} // namespace pcl
