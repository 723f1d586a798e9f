#pragma once

// The depth camera's intrinsics on the example programs' command lines: a calibration file (-intrinsics FILE) or
// the values themselves (-fx F -fy F -cx C -cy C, pixels, with -width W -height H where the data do not give the
// image size), exactly one of the two.

#include "command_line.h"

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/io/camera_intrinsics_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/common/input_error.h>

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace examples {

/** \brief Intrinsics as the command line gave them: a file, values, or nothing. */
struct IntrinsicsArguments
{
  std::string path; ///< -intrinsics FILE
  /** -fx -fy -cx -cy (and -width -height where asked for; 0 when not given). */
  std::optional<CameraIntrinsics> values;
  int width = 0;  ///< -width where asked for, pixels; 0 when not given
  int height = 0; ///< -height where asked for, pixels; 0 when not given

  bool given() const
  {
    return values.has_value() || !path.empty();
  }

  /** "-intrinsics FILE" or "-fx -fy -cx -cy", for messages and summaries. */
  std::string source() const
  {
    return path.empty() ? std::string("-fx -fy -cx -cy") : "-intrinsics " + path;
  }
};

/** \brief Reads -intrinsics FILE or -fx -fy -cx -cy; with `with_size` also -width -height (pixels), which values
 * then need and a file may use (for formats that state no size, or to pick one among several).
 * \throws UsageError for both a file and values, some of -fx -fy -cx -cy without the others, values that are not
 *         numbers or not positive focal lengths, -width or -height alone */
inline IntrinsicsArguments
readIntrinsicsArguments(CommandLine& command_line, bool with_size)
{
  IntrinsicsArguments arguments;
  command_line.text("-intrinsics", arguments.path, "a calibration file (ROS YAML, ViSP or OpenCV XML, ...)");
  CameraIntrinsics values;
  const Quantity focal = Quantity{"a focal length in pixels", "525"}.above(0.0);
  const Quantity principal = Quantity{"a principal point coordinate in pixels", "319.5"};
  const bool fx = command_line.value("-fx", values.fx, focal);
  const bool fy = command_line.value("-fy", values.fy, focal);
  const bool cx = command_line.value("-cx", values.cx, principal);
  const bool cy = command_line.value("-cy", values.cy, principal);
  const Quantity size = Quantity{"an image size in pixels", "640"}.atLeast(1.0);
  const bool width = with_size && command_line.value("-width", values.width, size);
  const bool height = with_size && command_line.value("-height", values.height, size);

  const bool any_value = fx || fy || cx || cy;
  if (!arguments.path.empty() && any_value)
    command_line.fail("-intrinsics and -fx -fy -cx -cy exclude each other: give the intrinsics either as a file or "
                      "as values, not both");
  command_line.allOrNone({"-fx", "-fy", "-cx", "-cy"}, "intrinsics as values (pixels)");
  if (width != height)
    command_line.fail(std::string(width ? "-width given without -height" : "-height given without -width") +
                      ": give the image size as both, in pixels");
  arguments.width = values.width;
  arguments.height = values.height;
  if (any_value) {
    if (with_size && !width)
      command_line.fail("-fx -fy -cx -cy need -width and -height, the image size in pixels");
    if (with_size)
      command_line.usage([&] { values.validate("-fx -fy -cx -cy -width -height"); });
    arguments.values = values;
  }
  return arguments;
}

/** \brief openDepthSequence() with the command line's intrinsics, which the library applies to every kind of
 * sequence (required by TUM and PCD folders, replacing the ViSP datasets' own; sized by the frames).
 * \throws what openDepthSequence() throws */
inline std::unique_ptr<DepthSequence>
openSequenceWithIntrinsics(const std::string& spec, const IntrinsicsArguments& arguments,
                           DepthSequenceOptions options = DepthSequenceOptions())
{
  options.intrinsics.path = arguments.path;
  options.intrinsics.intrinsics = arguments.values;
  return openDepthSequence(spec, options);
}

} // namespace examples
} // namespace cad_tracking
} // namespace pcl
