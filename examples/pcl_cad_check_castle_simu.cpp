// The renderer's real-data check, as a program: renders ViSP's Castle-simu model at the dataset's ground-truth poses
// and compares with the dataset's depth frames. Until the tracker exists this is the project's main job.
#include "command_line.h"

#include <pcl/cad_tracking/common/progress_bar.h>
#include <pcl/cad_tracking/evaluation/rendering_check.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/visualization/image_export.h>

#include <pcl/console/print.h>

#include <boost/filesystem.hpp>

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
      "Renders ViSP's Castle-simu CAD model at the ground-truth poses and compares with the dataset's depth.\n"
      "Usage: %s [options]\n"
      "  -frames first|all|i,j,k   frames to check, 0-based (default: first)\n"
      "  -root DIR                 dataset folder (default: %s)\n"
      "  -model cao|wrl|wrl+cube|FILE  CAD model: the .cao castle + cube (default), the dataset's chateau.wrl alone,\n"
      "                            chateau.wrl + cube, or any model file\n"
      "  -pp_shift PX              added to the dataset's (u0, v0) = (320, 240); -0.5 converts its +0.5-centred\n"
      "                            pixels to ours (default -0.5)\n"
      "  -out DIR                  write rendered, dataset and coverage PNGs of the last frame\n"
      "                            (default: out/castle_simu_check)\n"
      "Unknown options, stray arguments, repeated options and values that are not numbers are refused with exit\n"
      "status 2.\n",
      program, CastleSimuDataset::defaultRoot().c_str());
}

/** Pixels in the dataset but not in the model (red), in the model but not in the dataset (blue), in both (grey). */
RgbImage
coverageImage(const DepthFrame& rendered, const DepthFrame& dataset)
{
  RgbImage image(rendered.width, rendered.height);
  for (int v = 0; v < rendered.height; ++v)
    for (int u = 0; u < rendered.width; ++u) {
      const bool in_model = std::isfinite(rendered.at(u, v));
      const bool in_data = std::isfinite(dataset.at(u, v));
      if (in_model && in_data)
        image.set(u, v, 160, 160, 160);
      else if (in_data)
        image.set(u, v, 230, 40, 40);
      else if (in_model)
        image.set(u, v, 40, 80, 230);
    }
  return image;
}

void
printRow(const char* label, const DepthComparison& c)
{
  std::printf("%-8s %8zu %9zu %9zu %11.4f %9.4f %9.4f %9.3f %+10.4f\n", label, c.valid_in_both, c.only_in_b,
              c.only_in_a, c.median_abs_m * 1e3, c.p90_abs_m * 1e3, c.p99_abs_m * 1e3, c.max_abs_m * 1e3,
              c.mean_signed_m * 1e3);
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_check_castle_simu");
  if (command_line.helpRequested()) {
    printHelp(argv[0]);
    return 0;
  }
  try {
    std::string root = CastleSimuDataset::defaultRoot(), frames_text = "first", model_choice = "cao",
                out_dir = "out/castle_simu_check";
    double pp_shift = -0.5;
    command_line.text("-root", root, "the Castle-simu folder");
    command_line.text("-frames", frames_text, "first, all or comma-separated 0-based frame numbers");
    command_line.text("-model", model_choice, "cao, wrl, wrl+cube or a model file");
    command_line.value("-pp_shift", pp_shift, examples::Quantity{"pixels", "-0.5"});
    command_line.text("-out", out_dir, "an output folder");
    command_line.finish();
    std::vector<int> listed;
    if (frames_text != "first" && frames_text != "all") {
      if (frames_text.find_first_of("0123456789") == std::string::npos)
        command_line.fail("-frames: '" + frames_text + "' is neither first, all nor a list of frame numbers");
      listed = command_line.readList<int>("-frames", frames_text, examples::ListShape::atLeast(1, "frame numbers"),
                                          examples::Quantity{"a 0-based frame number", "0"}.atLeast(0));
    }

    const CastleSimuDataset dataset(root);
    std::vector<int> frames;
    if (frames_text == "first") {
      frames = {0};
    } else if (frames_text == "all") {
      for (int i = 0; i < dataset.numFrames(); ++i)
        frames.push_back(i);
    } else {
      for (const int frame : listed)
        if (frame >= dataset.numFrames())
          command_line.fail("-frames: frame " + std::to_string(frame) + " is beyond the dataset's last, " +
                            std::to_string(dataset.numFrames() - 1) + " (frames are 0-based)");
      frames = listed;
    }

    TriangleMesh model;
    if (model_choice == "cao")
      model = loadCadModel(dataset.modelParts());
    else if (model_choice == "wrl")
      model = loadCadModel(root + "/Models/chateau.wrl");
    else if (model_choice == "wrl+cube") {
      std::vector<CadModelPart> parts = dataset.modelParts();
      parts.front().path = root + "/Models/chateau.wrl"; // the scene's VRML in place of the .cao castle
      model = loadCadModel(parts);
    } else
      model = loadCadModel(model_choice);

    DepthRenderer renderer;
    ProgressBar progress("rendering Castle-simu", static_cast<int>(frames.size()));
    const RenderingCheckResult result = checkRenderingAgainstCastleSimu(dataset, model, frames, renderer, pp_shift,
                                                                        [&](int done, int) { progress.update(done); });
    progress.finish();

    const CameraIntrinsics k = dataset.depthIntrinsics(pp_shift);
    std::printf(
        "Castle-simu rendering check: model %s (%zu triangles), fx %.1f fy %.1f cx %.2f cy %.2f, %zu frame(s)\n",
        model_choice.c_str(), model.numTriangles(), k.fx, k.fy, k.cx, k.cy, frames.size());
    std::printf(
        "|rendered - dataset| over pixels valid in both, in mm; 'data only' = in the dataset, not in the model\n");
    std::printf("%-8s %8s %9s %9s %11s %9s %9s %9s %10s\n", "frame", "both", "data only", "model only", "median", "p90",
                "p99", "max", "mean(r-d)");
    for (const RenderingCheckFrame& frame : result.frames)
      printRow(std::to_string(frame.index).c_str(), frame.comparison);
    if (result.frames.size() > 1)
      printRow("all", result.pooled);
    const bool pass = result.pooled.median_abs_m <= 0.05e-3;
    std::printf("median %.4f mm %s the 0.05 mm bound\n", result.pooled.median_abs_m * 1e3, pass ? "meets" : "FAILS");

    if (!boost::filesystem::is_directory(out_dir))
      boost::filesystem::create_directories(out_dir);
    saveRgbPng(out_dir + "/castle_simu_rendered.png", falseColourDepth(result.last_rendered, 0.3, 0.9));
    saveRgbPng(out_dir + "/castle_simu_dataset.png", falseColourDepth(result.last_dataset, 0.3, 0.9));
    saveRgbPng(out_dir + "/castle_simu_coverage.png", coverageImage(result.last_rendered, result.last_dataset));
    std::printf("wrote %s/castle_simu_{rendered,dataset,coverage}.png (coverage: grey both, red data only, blue "
                "model only)\n",
                out_dir.c_str());
    return pass ? 0 : 1;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    print_error("%s\n", error.what());
    return 2;
  }
}
