// The core and io components: ViSP's Castle-simu read with the project's own readers (.bin depth frames, the .cao
// model, the ground-truth poses), tracked with the software renderer from the dataset's first pose. Exits non-zero,
// saying why, when a pose is off or a frame is not tracked.
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <algorithm>
#include <cstdio>
#include <iostream>

namespace pct = pcl::cad_tracking;

int
main()
{
  try {
    const pct::CastleSimuDataset dataset;
    const pct::CameraIntrinsics intrinsics = dataset.depthIntrinsics();
    const pct::TriangleMesh model = pct::loadCadModel(dataset.modelParts());
    pct::TrackerOptions options;
    options.renderer_backend = pct::DepthRendererBackend::SOFTWARE;
    pct::CadModelTracker tracker(model, intrinsics, options);
    tracker.reset(dataset.depthCameraFromModel(0));
    double sum_mm = 0.0, worst_mm = 0.0;
    const int num_frames = dataset.numFrames();
    for (int frame = 0; frame < num_frames; ++frame) {
      const pct::TrackingReport report = tracker.track(dataset.loadDepth(frame));
      if (!report.tracked) {
        std::cerr << "visp_consumer: frame " << frame << " not tracked: " << report.failure_reason << "\n";
        return 1;
      }
      const double error_mm =
          (report.camera_from_model.translation() - dataset.depthCameraFromModel(frame).translation()).norm() * 1e3;
      sum_mm += error_mm;
      worst_mm = std::max(worst_mm, error_mm);
    }
    std::printf("visp_consumer: Castle-simu, %d frames tracked, translation error mean %.4f mm, max %.4f mm\n",
                num_frames, sum_mm / num_frames, worst_mm);
    if (sum_mm / num_frames > 0.1 || worst_mm > 0.2) {
      std::cerr << "visp_consumer: the tracker is off by more than 0.1 mm mean / 0.2 mm max\n";
      return 1;
    }
  } catch (const std::exception& error) {
    std::cerr << "visp_consumer: " << error.what() << "\n";
    return 1;
  }
  std::cout << "visp_consumer: ok\n";
  return 0;
}
