// pcl_cad_render: renders the depth a camera with given intrinsics sees of a CAD model at a given pose, and writes it
// as a 16-bit depth PNG, an organized PCD and a false-colour PNG.
#include <pcl/cad_tracking/io/camera_intrinsics_io.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/pose_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/visualization/image_export.h>

#include <pcl/console/parse.h>
#include <pcl/console/print.h>

#include <cstdio>
#include <exception>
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
      "Usage: %s -model PART [-model PART ...] (-intrinsics FILE | -fx F -fy F -cx C -cy C) -width W -height H\n"
      "          (-pose NUMBERS | -pose_file FILE) [-out PREFIX] [-units_per_metre U] [-renderer vtk|software]\n"
      "  -model PART         a CAD file (.ply .stl .obj .vtk .vtp .wrl .cao), optionally with a placement and a unit\n"
      "                      scale: PATH@r00,r01,...,r33 (4x4 model_from_part, metres) and/or PATH@scale=0.001;\n"
      "                      repeat -model to combine parts\n"
      "  -intrinsics FILE    ROS camera_info YAML or ViSP camera XML (pixel centres at integers, as OpenCV)\n"
      "  -fx -fy -cx -cy     intrinsics in pixels instead of a file; -width -height the image size in pixels\n"
      "  -pose NUMBERS       camera_from_model: 16 numbers (4x4 row-major) or 6 (tx,ty,tz in m, rx,ry,rz axis-angle "
      "rad)\n"
      "  -pose_file FILE     camera_from_model as a 4x4 matrix text file (ViSP CameraPose format)\n"
      "  -out PREFIX         output prefix (default: render): PREFIX_depth.png, PREFIX.pcd, PREFIX_false_colour.png\n"
      "  -units_per_metre U  depth PNG units (default 1000 = millimetres; TUM RGB-D uses 5000)\n"
      "  -renderer NAME      vtk (default: VTK's OpenGL pipeline, needs an X display or Xvfb) or software (the CPU\n"
      "                      rasterizer, no display needed); both give the same image\n",
      program);
}

} // namespace

int
main(int argc, char** argv)
{
  if (argc == 1 || pcl::console::find_switch(argc, argv, "-h") || pcl::console::find_switch(argc, argv, "--help")) {
    printHelp(argv[0]);
    return argc == 1 ? 1 : 0;
  }
  try {
    std::vector<CadModelPart> parts;
    for (int i = 1; i + 1 < argc; ++i)
      if (std::string(argv[i]) == "-model")
        parts.push_back(parseCadModelPart(argv[i + 1]));
    if (parts.empty())
      throw std::invalid_argument("no -model given (see -h)");

    int width = 0, height = 0;
    pcl::console::parse_argument(argc, argv, "-width", width);
    pcl::console::parse_argument(argc, argv, "-height", height);
    CameraIntrinsics intrinsics;
    std::string intrinsics_path;
    if (pcl::console::parse_argument(argc, argv, "-intrinsics", intrinsics_path) >= 0) {
      intrinsics = loadCameraIntrinsics(intrinsics_path, width, height);
    } else {
      pcl::console::parse_argument(argc, argv, "-fx", intrinsics.fx);
      pcl::console::parse_argument(argc, argv, "-fy", intrinsics.fy);
      pcl::console::parse_argument(argc, argv, "-cx", intrinsics.cx);
      pcl::console::parse_argument(argc, argv, "-cy", intrinsics.cy);
      intrinsics.width = width;
      intrinsics.height = height;
      intrinsics.validate("command-line intrinsics (-fx -fy -cx -cy -width -height)");
    }

    std::string pose_text, pose_path;
    Eigen::Isometry3d camera_from_model;
    if (pcl::console::parse_argument(argc, argv, "-pose_file", pose_path) >= 0)
      camera_from_model = loadPoseMatrixText(pose_path);
    else if (pcl::console::parse_argument(argc, argv, "-pose", pose_text) >= 0)
      camera_from_model = parsePoseText(pose_text, "-pose");
    else
      throw std::invalid_argument("no -pose or -pose_file given (see -h)");

    std::string prefix = "render";
    double units_per_metre = 1000.0;
    pcl::console::parse_argument(argc, argv, "-out", prefix);
    pcl::console::parse_argument(argc, argv, "-units_per_metre", units_per_metre);
    std::string renderer_name = "vtk";
    pcl::console::parse_argument(argc, argv, "-renderer", renderer_name);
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
    saveRgbPng(prefix + "_false_colour.png", falseColourDepth(depth));
    std::printf("rendered %zu triangles at %d x %d (%s renderer): %zu pixels with depth (%.1f %%), draw %.2f ms, "
                "read-back %.2f ms\n",
                model.numTriangles(), intrinsics.width, intrinsics.height, toString(backend).c_str(), valid,
                100.0 * static_cast<double>(valid) / static_cast<double>(depth.depth_m.size()),
                renderer.lastTiming().draw_ms, renderer.lastTiming().readback_ms);
    std::printf("wrote %s_depth.png (16-bit, %.0f units per metre), %s.pcd (organized, camera frame, metres), "
                "%s_false_colour.png\n",
                prefix.c_str(), units_per_metre, prefix.c_str(), prefix.c_str());
    return 0;
  } catch (const std::exception& error) {
    print_error("%s\n", error.what());
    return 2;
  }
}
