// pcl_cad_render: renders the depth a camera with given intrinsics sees of a CAD model at a given pose, and writes it
// as a 16-bit depth PNG, an organized PCD and a false-colour PNG.
#include "command_line.h"
#include "intrinsics_arguments.h"

#include <pcl/cad_tracking/io/camera_intrinsics_io.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/visualization/image_export.h>

#include <pcl/console/print.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::console::print_error;
using pcl::console::print_info;

namespace {

void
printHelp(const char* program)
{
  print_info(
      "Renders the depth image of a CAD model seen by a pinhole camera.\n"
      "Usage: %s -model PART [-model PART ...] (-intrinsics FILE [-width W -height H] | -fx F -fy F -cx C -cy C\n"
      "          -width W -height H) (-pose NUMBERS | -pose_file FILE) [-out PREFIX] [-units_per_metre U]\n"
      "          [-renderer vtk|software]\n"
      "  -model PART         a CAD file (.ply .stl .obj .vtk .vtp .wrl .cao), optionally with a placement and a unit\n"
      "                      scale: PATH@r00,r01,...,r33 (4x4 model_from_part, metres) and/or PATH@scale=0.001;\n"
      "                      repeat -model to combine parts\n"
      "  -intrinsics FILE    ROS camera_info YAML, ViSP or OpenCV XML, ... (pixel centres at integers, as OpenCV);\n"
      "                      -width -height size a file that states no size and must agree with one that does\n"
      "  -fx -fy -cx -cy     intrinsics in pixels instead of a file, all four, with -width -height the image size in\n"
      "                      pixels\n"
      "  -pose NUMBERS       camera_from_model: 16 numbers (4x4 row-major) or 6 (tx,ty,tz in m, rx,ry,rz axis-angle "
      "rad)\n"
      "  -pose_file FILE     camera_from_model as a 4x4 matrix text file (ViSP CameraPose format); not with -pose\n"
      "  -out PREFIX         output prefix (default: render): PREFIX_depth.png, PREFIX.pcd, PREFIX_false_colour.png\n"
      "  -units_per_metre U  depth PNG units, more than 0 (default 1000 = millimetres; TUM RGB-D uses 5000)\n"
      "  -renderer NAME      vtk (default: VTK's OpenGL pipeline, needs an X display or Xvfb) or software (the CPU\n"
      "                      rasterizer, no display needed); both give the same image\n"
      "Every argument must belong to an option: unknown options, stray arguments, repeated options (but -model) and\n"
      "values that are not numbers are refused with exit status 2.\n",
      program);
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_render");
  if (command_line.empty() || command_line.helpRequested()) {
    printHelp(argv[0]);
    return command_line.empty() ? 1 : 0;
  }
  try {
    const std::vector<std::string> part_specs = command_line.texts("-model", "a CAD model part (see -h)");
    const examples::IntrinsicsArguments intrinsics_arguments = examples::readIntrinsicsArguments(command_line, true);
    std::string pose_text, pose_path;
    const bool pose_given = command_line.text("-pose", pose_text, "camera_from_model, 16 or 6 comma-separated numbers");
    const bool pose_file_given = command_line.text("-pose_file", pose_path, "a 4x4 matrix text file");
    std::string prefix = "render";
    double units_per_metre = 1000.0;
    command_line.text("-out", prefix, "an output prefix");
    command_line.value("-units_per_metre", units_per_metre,
                       examples::Quantity{"depth PNG units per metre", "1000"}.above(0));
    std::string renderer_name = "vtk";
    command_line.choice("-renderer", renderer_name, {"vtk", "software"});
    command_line.finish();

    if (part_specs.empty())
      command_line.fail("no -model given (see -h)");
    if (!intrinsics_arguments.given())
      command_line.fail("no intrinsics given: -intrinsics FILE, or -fx -fy -cx -cy with -width -height");
    command_line.atMostOne({"-pose", "-pose_file"});
    if (!pose_given && !pose_file_given)
      command_line.fail("no -pose or -pose_file given (see -h)");
    std::vector<CadModelPart> parts;
    for (const std::string& part_spec : part_specs)
      parts.push_back(command_line.usage([&] { return parseCadModelPart(part_spec); }));
    const Eigen::Isometry3d camera_from_model =
        pose_given ? command_line.usage([&] { return parsePoseText(pose_text, "-pose"); })
                   : loadPoseMatrixText(pose_path);
    // -width -height size a file that states no size, and must agree with one that does.
    const CameraIntrinsics intrinsics =
        intrinsics_arguments.values
            ? *intrinsics_arguments.values
            : loadCameraIntrinsics(intrinsics_arguments.path, intrinsics_arguments.width, intrinsics_arguments.height);
    const DepthRendererBackend backend = parseDepthRendererBackend(renderer_name);

    const TriangleMesh model = loadCadModel(parts);
    DepthRenderer renderer(backend);
    renderer.setIntrinsics(intrinsics);
    renderer.setModel(model);
    const DepthFrame depth = renderer.render(camera_from_model);
    const std::size_t valid = depth.countValid();
    if (valid == 0)
      pcl::console::print_warn("the model is not in view at this pose: every pixel is empty\n");

    saveDepthPng(prefix + "_depth.png", depth, units_per_metre);
    saveOrganizedPcd(prefix + ".pcd", depth, intrinsics);
    // The colour ramp spans the valid depth, min to max, which the colour bar beside the image states in metres.
    double min_depth_m = 0.0, max_depth_m = 1.0;
    if (valid > 0) {
      min_depth_m = std::numeric_limits<double>::infinity();
      max_depth_m = -std::numeric_limits<double>::infinity();
      for (const float z : depth.depth_m)
        if (std::isfinite(z) && z > 0.0f) {
          min_depth_m = std::min(min_depth_m, static_cast<double>(z));
          max_depth_m = std::max(max_depth_m, static_cast<double>(z));
        }
      if (!(max_depth_m > min_depth_m))
        max_depth_m = min_depth_m + 1e-3; // a single depth: any non-empty range shows it
    }
    saveRgbPng(prefix + "_false_colour.png",
               addDepthColourBar(falseColourDepth(depth, min_depth_m, max_depth_m), min_depth_m, max_depth_m));
    std::printf("rendered %zu triangles at %d x %d (%s renderer): %zu pixels with depth (%.1f %%), draw %.2f ms, "
                "read-back %.2f ms\n",
                model.numTriangles(), intrinsics.width, intrinsics.height, toString(backend).c_str(), valid,
                100.0 * static_cast<double>(valid) / static_cast<double>(depth.depth_m.size()),
                renderer.lastTiming().draw_ms, renderer.lastTiming().readback_ms);
    std::printf("wrote %s_depth.png (16-bit, %.0f units per metre), %s.pcd (organized, camera frame, metres), "
                "%s_false_colour.png (colour bar %.3f to %.3f m, the valid depth's min to max)\n",
                prefix.c_str(), units_per_metre, prefix.c_str(), prefix.c_str(), min_depth_m, max_depth_m);
    return 0;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    print_error("%s\n", error.what());
    return 2;
  }
}
