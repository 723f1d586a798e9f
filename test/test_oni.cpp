// ONI recordings through OpenNI2's own drivers: the project's virtual device records sequences with openni::Recorder,
// Debian's OniFile plays them back. Round trips are exact in millimetres; bad files are InputErrors naming them.
#include "test_support.h"

#include <pcl/cad_tracking/evaluation/pose_errors.h>
#include <pcl/cad_tracking/io/camera_intrinsics_io.h>
#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/oni_io.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/tracker/cad_model_tracker.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <atomic>
#include <memory>
#include <thread>
#include <vector>
#include <string>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::test::expectInputError;
using pcl::cad_tracking::test::ScratchDirectoryTest;

namespace {

bool
castleSimuInstalled()
{
  return std::filesystem::exists(CastleSimuDataset::defaultRoot());
}

/** Every pixel of `played` is the millimetre depthMetresToOniMillimetres() makes of `source`'s, 0 as NaN. */
void
expectSameMillimetres(const DepthFrame& source, const DepthFrame& played, const std::string& what)
{
  ASSERT_EQ(source.width, played.width) << what;
  ASSERT_EQ(source.height, played.height) << what;
  std::size_t mismatches = 0;
  for (std::size_t i = 0; i < source.depth_m.size(); ++i) {
    const std::uint16_t expected_mm = depthMetresToOniMillimetres(source.depth_m[i]);
    const float played_m = played.depth_m[i];
    const bool same = expected_mm == 0 ? std::isnan(played_m) : played_m == static_cast<float>(expected_mm) * 0.001f;
    mismatches += same ? 0 : 1;
  }
  EXPECT_EQ(mismatches, 0u) << what;
}

class OniRoundTrip : public ScratchDirectoryTest
{
};

} // namespace

TEST(OniDrivers, TheBuildTreesDriverFolderHoldsOurDriverAndOniFile)
{
  const std::filesystem::path folder = oniDriverFolder();
  EXPECT_TRUE(std::filesystem::exists(folder / oniVirtualDriverFileName())) << folder;
  EXPECT_TRUE(std::filesystem::exists(folder / "libOniFile.so.0")) << folder;
}

TEST(OniMillimetres, RoundsToTheNearestMillimetreAndMapsMissingToZero)
{
  EXPECT_EQ(depthMetresToOniMillimetres(0.5004f), 500);
  EXPECT_EQ(depthMetresToOniMillimetres(0.5006f), 501);
  EXPECT_EQ(depthMetresToOniMillimetres(std::nanf("")), 0);
  EXPECT_EQ(depthMetresToOniMillimetres(-1.0f), 0);
  EXPECT_EQ(depthMetresToOniMillimetres(0.0004f), 0);
  EXPECT_EQ(depthMetresToOniMillimetres(70.0f), 0);
}

TEST_F(OniRoundTrip, CastleSimuRoundTripIsExactInMillimetres)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const std::unique_ptr<DepthSequence> source = openCastleSimuSequence();
  const std::string oni = path("castle.oni");
  const pcl::cad_tracking::OniRecording recording = recordOni("castle-simu", oni);
  EXPECT_EQ(recording.frames, source->size());
  EXPECT_TRUE(std::filesystem::exists(oni + ".yaml"));

  // Through openDepthSequence's dispatch, as pcl_cad_track -sequence FILE.oni opens it.
  const std::unique_ptr<DepthSequence> played = openDepthSequence(oni);
  ASSERT_EQ(played->size(), source->size());
  const CameraIntrinsics expected = source->intrinsics();
  const CameraIntrinsics got = played->intrinsics();
  EXPECT_EQ(got.width, expected.width);
  EXPECT_EQ(got.height, expected.height);
  EXPECT_EQ(got.fx, expected.fx);
  EXPECT_EQ(got.fy, expected.fy);
  EXPECT_EQ(got.cx, expected.cx);
  EXPECT_EQ(got.cy, expected.cy);
  EXPECT_DOUBLE_EQ(got.depth_scale_m_per_unit, 0.001);
  EXPECT_NE(describeOniSequence(*played).find(".oni.yaml"), std::string::npos) << describeOniSequence(*played);
  EXPECT_NE(describeOniSequence(*played).find("registration off"), std::string::npos);
  std::size_t valid = 0;
  for (int i = 0; i < source->size(); ++i) {
    const DepthFrame played_depth = played->frame(i).depth;
    expectSameMillimetres(source->frame(i).depth, played_depth, "frame " + std::to_string(i));
    valid += played_depth.countValid();
  }
  EXPECT_GT(valid, 0u);
  std::printf("castle-simu: %d frames recorded and played back, %zu valid pixels, identical in millimetres\n",
              played->size(), valid);

  // Going back rewinds: the same frame again.
  expectSameMillimetres(source->frame(2).depth, played->frame(2).depth, "frame 2 after the last frame");
}

TEST_F(OniRoundTrip, WithoutTheSidecarIntrinsicsComeFromGivenValuesOrTheFieldOfView)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const std::string oni = path("castle.oni");
  recordOni("castle-simu", oni, 2);
  std::filesystem::remove(oni + ".yaml");
  const CameraIntrinsics truth = openCastleSimuSequence()->intrinsics();

  const std::unique_ptr<DepthSequence> from_fov = openOniSequence(oni);
  EXPECT_EQ(from_fov->size(), 2);
  EXPECT_NEAR(from_fov->intrinsics().fx, truth.fx, 1e-4 * truth.fx); // the field of view is stored as a float
  EXPECT_NEAR(from_fov->intrinsics().fy, truth.fy, 1e-4 * truth.fy);
  EXPECT_EQ(from_fov->intrinsics().cx, (truth.width - 1) / 2.0);
  EXPECT_EQ(from_fov->intrinsics().cy, (truth.height - 1) / 2.0);
  EXPECT_NE(describeOniSequence(*from_fov).find("field of view"), std::string::npos);

  DepthSequenceOptions options;
  CameraIntrinsics given = truth;
  given.width = 0;
  given.height = 0;
  options.intrinsics.intrinsics = given;
  const std::unique_ptr<DepthSequence> from_values = openDepthSequence(oni, options);
  EXPECT_EQ(from_values->intrinsics().cx, truth.cx);
  EXPECT_EQ(from_values->intrinsics().width, truth.width);
}

TEST_F(OniRoundTrip, TumFolderRoundTripIsExactInMillimetres)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  // A TUM-layout folder (5000 units per metre PNGs, depth_camera.yaml) made of three Castle-simu frames.
  const std::unique_ptr<DepthSequence> castle = openCastleSimuSequence();
  std::filesystem::create_directories(dir_ / "tum" / "depth");
  std::ofstream list(path("tum/depth.txt"));
  for (int i = 0; i < 3; ++i) {
    const std::string name = "depth/" + std::to_string(i) + ".png";
    saveDepthPng(path("tum/" + name), castle->frame(i).depth, 5000.0);
    list << (1.0 + i / 30.0) << ' ' << name << '\n';
  }
  list.close();
  CameraIntrinsics intrinsics = castle->intrinsics();
  intrinsics.depth_scale_m_per_unit = 0.0002;
  saveRosCameraInfoYaml(path("tum/depth_camera.yaml"), intrinsics);

  const std::string folder = std::filesystem::absolute(path("tum")).string();
  const std::unique_ptr<DepthSequence> source = openDepthSequence(folder);
  const std::string oni = path("tum.oni");
  EXPECT_EQ(recordOni(folder, oni).frames, 3); // URI pcl_cad_tracking:///tmp/.../tum
  const std::unique_ptr<DepthSequence> played = openDepthSequence(oni);
  ASSERT_EQ(played->size(), 3);
  EXPECT_EQ(played->intrinsics().fx, intrinsics.fx);
  for (int i = 0; i < 3; ++i)
    expectSameMillimetres(source->frame(i).depth, played->frame(i).depth, "TUM frame " + std::to_string(i));
}

TEST_F(OniRoundTrip, TrackerFollowsCastleSimuPlayedBack)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const std::unique_ptr<DepthSequence> source = openCastleSimuSequence();
  const std::string oni = path("castle.oni");
  const int frames = 4;
  recordOni("castle-simu", oni, frames);
  const std::unique_ptr<DepthSequence> played = openOniSequence(oni);
  CadModelTracker tracker(loadCadModel(source->modelParts()), played->intrinsics());
  tracker.reset(*source->initialCameraFromModel());
  for (int i = 0; i < frames; ++i) {
    const TrackingReport report = tracker.track(played->frame(i).depth);
    EXPECT_TRUE(report.tracked) << "frame " << i;
    const PoseError error = computePoseError(*source->frame(i).ground_truth_camera_from_model, tracker.pose());
    EXPECT_LT(error.translation_m, 1e-3) << "frame " << i;
    std::printf("castle-simu from ONI, frame %d: %.4f mm, %.5f deg\n", i, error.translation_m * 1e3,
                error.rotation_deg);
  }
}

TEST_F(OniRoundTrip, PlaybackReadsOnThroughTheWrapAndSurvivesManyClosesUnderCpuLoad)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const std::unique_ptr<DepthSequence> source = openCastleSimuSequence();
  const std::string oni = path("castle.oni");
  const int frames = 5;
  recordOni("castle-simu", oni, frames);

  // Any order of reads gives the recorded frames: forward, back (through the player's wrap), the same one twice.
  {
    const std::unique_ptr<DepthSequence> played = openOniSequence(oni);
    for (const int index : {0, 1, 2, 3, 4, 1, 1, 4, 0, 3})
      expectSameMillimetres(source->frame(index).depth, played->frame(index).depth, "frame " + std::to_string(index));
  }

  // Debian's libOniFile segfaulted in its player thread when a playback was closed while that thread ran (about one
  // close in 300 with the CPU busy: CI lost a run to it). Busy threads here make that timing likely.
  std::atomic<bool> stop{false};
  std::vector<std::thread> busy;
  for (int i = 0; i < 3; ++i)
    busy.emplace_back([&stop] {
      volatile double sink = 0.0;
      while (!stop.load(std::memory_order_relaxed))
        sink = sink + 1.0;
    });
  const int playbacks = 150;
  int completed = 0;
  for (int playback = 0; playback < playbacks; ++playback) {
    const std::unique_ptr<DepthSequence> played = openOniSequence(oni);
    for (int i = 0; i < frames; ++i)
      played->frame(i);
    if (played->frame(playback % frames).depth.countValid() > 0)
      ++completed;
  }
  stop = true;
  for (std::thread& thread : busy)
    thread.join();
  EXPECT_EQ(completed, playbacks);
}

TEST_F(OniRoundTrip, BadFilesAreInputErrorsNamingThem)
{
  expectInputError([&] { openOniSequence(path("missing.oni")); }, path("missing.oni"));
  expectInputError([&] { openDepthSequence(path("missing.oni")); }, path("missing.oni"));
  const std::string text = write("notes.oni", "this is a text file, not a recording\n");
  expectInputError([&] { openOniSequence(text); }, text);
  const std::string empty = write("empty.oni", std::string());
  expectInputError([&] { openOniSequence(empty); }, empty);
  std::filesystem::create_directories(dir_ / "folder.oni");
  expectInputError([&] { openOniSequence(path("folder.oni")); }, path("folder.oni"));

  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed (the truncated recording is made from it)";
  const std::string oni = path("castle.oni");
  recordOni("castle-simu", oni, 3);
  const auto size = std::filesystem::file_size(oni);
  // OpenNI's Recorder leaves the file about twice as long as its records (zeros after the END record), so these
  // cuts all fall inside the records: the header, the first frame, the second.
  for (const double fraction : {0.01, 0.2, 0.35}) {
    const std::string truncated = path("truncated_" + std::to_string(static_cast<int>(fraction * 100)) + ".oni");
    std::filesystem::copy_file(oni, truncated);
    std::filesystem::resize_file(truncated, static_cast<std::uintmax_t>(static_cast<double>(size) * fraction));
    expectInputError(
        [&] {
          const std::unique_ptr<DepthSequence> sequence = openOniSequence(truncated);
          for (int i = 0; i < sequence->size(); ++i)
            sequence->frame(i);
        },
        truncated);
  }
}

TEST_F(OniRoundTrip, UnknownSequencesAreRefusedWithTheirName)
{
  try {
    recordOni(path("no_such_folder"), path("x.oni"));
    ADD_FAILURE() << "expected an error";
  } catch (const std::exception& error) {
    EXPECT_NE(std::string(error.what()).find("no_such_folder"), std::string::npos) << error.what();
  }
}
