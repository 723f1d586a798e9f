// Uses the installed pcl_cad_tracking the way its README tells a PCL user to: ProjectiveIcp on the library's depth
// pyramids inside a stock PCL pipeline (a PCL rejector added to its defaults) and CadModelTracker on ViSP's Castle-simu (real data with exact
// ground truth). Exits non-zero, saying why, when a number is off.
#include <pcl/cad_tracking/depth/depth_pyramid.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/registration/projective_icp.h>
#include <pcl/cad_tracking/renderer/depth_renderer.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <pcl/point_types.h>
#include <pcl/registration/correspondence_rejection_one_to_one.h>

#include <cmath>
#include <cstdio>
#include <iostream>

namespace pct = pcl::cad_tracking;

namespace {

/** The library's 3-level pyramid of organized clouds with normals, level 0 = full resolution. */
std::vector<pcl::PointCloud<pcl::PointNormal>::ConstPtr>
pyramidClouds(const pct::DepthFrame& depth, const pct::CameraIntrinsics& k)
{
  pct::DepthPyramid pyramid;
  pyramid.build(depth, k, pct::DepthPyramidOptions::forRenderedDepth());
  std::vector<pcl::PointCloud<pcl::PointNormal>::ConstPtr> levels;
  for (int level = 0; level < pyramid.numLevels(); ++level)
    levels.emplace_back(new pcl::PointCloud<pcl::PointNormal>(pyramid.level(level).points_camera));
  return levels;
}

} // namespace

int
main()
{
  try {
    const pct::CastleSimuDataset dataset;
    const pct::CameraIntrinsics k = dataset.depthIntrinsics();
    const pct::TriangleMesh model = pct::loadCadModel(dataset.modelParts());

    // 1. ProjectiveIcp composed with a stock PCL rejector: render two poses 1 cm apart and align them (the modular
    //    path, since a PCL rejector joined the defaults).
    pct::DepthRenderer::Ptr renderer(new pct::DepthRenderer);
    renderer->setIntrinsics(k);
    renderer->setModel(model);
    const Eigen::Isometry3d target_pose = dataset.depthCameraFromModel(20);
    Eigen::Isometry3d moved = Eigen::Isometry3d::Identity();
    moved.translation() = Eigen::Vector3d(0.01, 0.0, 0.0);
    const auto source = pyramidClouds(renderer->render(moved * target_pose), k);
    const auto target = pyramidClouds(renderer->render(target_pose), k);
    pct::ProjectiveIcp<pcl::PointNormal, pcl::PointNormal>::Ptr icp(new pct::ProjectiveIcp<pcl::PointNormal,
                                                                                          pcl::PointNormal>);
    // Projective association can pair several source points with one target pixel; PCL's one-to-one rejector keeps
    // the closest. (PCL's median-distance rejector at factor 3 is a poor partner: the distances are squared, as in
    // PCL's own estimations, and trimming to 1.7 median distances drops the side faces that hold this view's x,
    // leaving a 9 mm sliding solution.)
    icp->addCorrespondenceRejector(pcl::registration::CorrespondenceRejectorOneToOne::Ptr(
        new pcl::registration::CorrespondenceRejectorOneToOne));
    icp->setInputSourcePyramid(source);
    icp->setInputTargetPyramid(target);
    icp->setTargetIntrinsics(k);
    pcl::PointCloud<pcl::PointNormal> aligned;
    icp->align(aligned);
    int iterations = 0;
    for (const pct::ProjectiveIcpLevelReport& level : icp->getResult().levels)
      iterations += level.iterations;
    const double icp_error_mm =
        (icp->getFinalTransformation().topRightCorner<3, 1>().cast<double>() + Eigen::Vector3d(0.01, 0.0, 0.0))
            .norm() *
        1000.0;
    std::printf("ProjectiveIcp + pcl::CorrespondenceRejectorOneToOne: converged %d, %d iterations, fused %d, "
                "translation error %.4f mm, fitness %.3g m^2\n",
                icp->hasConverged() ? 1 : 0, iterations, icp->lastRunWasFused() ? 1 : 0,
                icp_error_mm, icp->getFitnessScore());
    if (!icp->hasConverged() || icp->lastRunWasFused() || icp_error_mm > 0.5 || !(icp->getFitnessScore() < 1e-5)) {
      std::cerr << "consumer: ProjectiveIcp composed with a PCL rejector did not recover the 1 cm offset: "
                << icp->getResult().failure_reason << "\n";
      return 1;
    }

    // 2. The tracker on the first 10 real Castle-simu frames from the dataset's first pose.
    pct::CadModelTracker::Ptr tracker(new pct::CadModelTracker(model, k));
    tracker->reset(dataset.depthCameraFromModel(0));
    double worst_mm = 0.0;
    for (int frame = 0; frame < 10; ++frame) {
      const pct::TrackingReport report = tracker->track(dataset.loadDepth(frame));
      const double error_mm =
          (report.camera_from_model.translation() - dataset.depthCameraFromModel(frame).translation()).norm() * 1000.0;
      worst_mm = std::max(worst_mm, error_mm);
      if (!report.tracked) {
        std::cerr << "consumer: frame " << frame << " not tracked: " << report.failure_reason << "\n";
        return 1;
      }
    }
    std::printf("CadModelTracker on Castle-simu frames 0-9: worst translation error %.4f mm\n", worst_mm);
    if (worst_mm > 1.0) {
      std::cerr << "consumer: the tracker is off by more than 1 mm\n";
      return 1;
    }
  } catch (const std::exception& error) {
    std::cerr << "consumer: " << error.what() << "\n";
    return 1;
  }
  std::cout << "consumer: ok\n";
  return 0;
}
