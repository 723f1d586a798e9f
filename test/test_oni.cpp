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

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>
#include <sys/wait.h>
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

/** A pose as -initial_pose's 16 comma-separated numbers, exactly (17 significant digits). */
std::string
poseArgument(const Eigen::Matrix4d& camera_from_model)
{
  std::string text;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      char number[32];
      std::snprintf(number, sizeof(number), "%.17g", camera_from_model(r, c));
      text += (text.empty() ? "" : ",") + std::string(number);
    }
  return text;
}

/** One pose of a TUM trajectory pcl_cad_track wrote: its Castle-simu frame (timestamps are frame / 30 s) and
 * camera_from_model (the file holds model_from_camera). */
struct TumPose
{
  int frame = 0;
  Eigen::Isometry3d camera_from_model = Eigen::Isometry3d::Identity();
};

std::vector<TumPose>
readTumPoses(const std::string& path)
{
  std::vector<TumPose> poses;
  std::ifstream trajectory(path);
  std::string row;
  while (std::getline(trajectory, row)) {
    if (row.empty() || row[0] == '#')
      continue;
    std::istringstream fields(row);
    double t, x, y, z, qx, qy, qz, qw;
    EXPECT_TRUE(fields >> t >> x >> y >> z >> qx >> qy >> qz >> qw) << row;
    Eigen::Isometry3d model_from_camera = Eigen::Isometry3d::Identity();
    model_from_camera.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    model_from_camera.translation() = Eigen::Vector3d(x, y, z);
    poses.push_back({static_cast<int>(std::lround(t * 30.0)), model_from_camera.inverse()});
  }
  return poses;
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

TEST_F(OniRoundTrip, APcdFolderIsRecordedWithTheIntrinsicsItIsGiven)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  // A folder of organized PCD clouds made of three Castle-simu frames: the clouds carry no intrinsics.
  const std::unique_ptr<DepthSequence> castle = openCastleSimuSequence();
  const CameraIntrinsics truth = castle->intrinsics();
  std::filesystem::create_directories(dir_ / "pcd");
  for (int i = 0; i < 3; ++i)
    saveOrganizedPcd(path("pcd/frame_" + std::to_string(i) + ".pcd"), castle->frame(i).depth, truth);
  const std::string folder = std::filesystem::absolute(path("pcd")).string();
  EXPECT_THROW(recordOni(folder, path("none.oni")), std::exception) << "a PCD folder without intrinsics";

  // Given as a file (the library) and as values (the program): the played-back frames are the folder's.
  const std::string calibration = path("pcd_camera.yaml");
  saveRosCameraInfoYaml(calibration, truth);
  IntrinsicsSource from_file;
  from_file.path = calibration;
  const OniRecording recording = recordOni(folder, path("pcd.oni"), 0, from_file);
  EXPECT_EQ(recording.frames, 3);
  DepthSequenceOptions folder_options;
  folder_options.intrinsics = from_file;
  const std::unique_ptr<DepthSequence> source = openDepthSequence(folder, folder_options);
  const std::unique_ptr<DepthSequence> played = openOniSequence(path("pcd.oni"));
  EXPECT_EQ(played->intrinsics().cx, truth.cx);
  EXPECT_EQ(played->intrinsics().fx, truth.fx);
  for (int i = 0; i < 3; ++i)
    expectSameMillimetres(source->frame(i).depth, played->frame(i).depth, "PCD frame " + std::to_string(i));

  const std::filesystem::path program =
      std::filesystem::read_symlink("/proc/self/exe").parent_path() / "pcl_cad_record_oni";
  char values[160];
  std::snprintf(values, sizeof(values), "-fx %.17g -fy %.17g -cx %.17g -cy %.17g", truth.fx, truth.fy, truth.cx,
                truth.cy);
  const std::string command = program.string() + " -sequence " + folder + " -out " + path("values.oni") + " " +
                              values + " > " + path("record.log") + " 2>&1";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const std::unique_ptr<DepthSequence> from_values = openOniSequence(path("values.oni"));
  EXPECT_EQ(from_values->intrinsics().cy, truth.cy);
  for (int i = 0; i < 3; ++i)
    expectSameMillimetres(source->frame(i).depth, from_values->frame(i).depth, "PCD frame " + std::to_string(i));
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

TEST_F(OniRoundTrip, TheLiveCameraRunsOnItsOwnClockAndASlowReaderLosesFramesAndIsToldSo)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const std::unique_ptr<DepthSequence> source = openCastleSimuSequence();
  LiveCameraOptions options;
  options.frame_timeout_s = 0.5;
  for (const int reader_ms : {0, 100}) {
    const std::unique_ptr<FrameSource> camera = openOpenNi2Camera(oniVirtualCameraUri("castle-simu", 30), {}, options);
    // A stream and nothing more: no length, no frame by index.
    EXPECT_FALSE(camera->length().has_value());
    EXPECT_TRUE(camera->isLive());
    EXPECT_FALSE(camera->hasGroundTruth());
    EXPECT_FALSE(camera->initialCameraFromModel().has_value());
    EXPECT_TRUE(camera->endReason().empty());
    int taken = 0;
    SequenceFrame frame;
    while (camera->next(frame)) {
      ASSERT_TRUE(frame.readable()) << frame.read_error;
      EXPECT_EQ(frame.index, taken);
      // The frame is the source's frame the device index names (1-based), exact in millimetres.
      const long long device_index = liveCameraCounts(*camera)->last_device_index;
      expectSameMillimetres(source->frame(static_cast<int>(device_index - 1)).depth, frame.depth,
                            "device frame " + std::to_string(device_index));
      EXPECT_DOUBLE_EQ(frame.timestamp_s,
                       std::llround(source->frameHeader(static_cast<int>(device_index - 1)).timestamp_s * 1e6) * 1e-6);
      ++taken;
      std::this_thread::sleep_for(std::chrono::milliseconds(reader_ms));
    }
    // The end of the stream is next() returning false, with the reason, and it stays ended.
    const std::string end = camera->endReason();
    EXPECT_FALSE(camera->next(frame));
    const LiveCameraCounts counts = *liveCameraCounts(*camera);
    std::printf("reader %d ms per frame: took %d, dropped %d, device frames %lld-%lld; %s\n", reader_ms,
                counts.taken_frames, counts.dropped_frames, counts.first_device_index, counts.last_device_index,
                end.c_str());
    EXPECT_NE(end.find("delivered no frame for 0.5 s"), std::string::npos) << end;
    EXPECT_EQ(counts.taken_frames, taken);
    // Every frame the camera delivered from the first taken to the last was either taken or counted as dropped.
    EXPECT_EQ(counts.taken_frames + counts.dropped_frames, counts.last_device_index - counts.first_device_index + 1);
    EXPECT_EQ(counts.last_device_index, source->size()); // the camera delivers to its last frame regardless
    if (reader_ms == 0) {
      EXPECT_GE(counts.taken_frames, source->size() / 2); // a reader faster than the camera takes most frames
    } else {
      // 100 ms per frame against a 33 ms camera: about two of three frames are lost, and the counts say so.
      EXPECT_LE(counts.taken_frames, source->size() / 2);
      EXPECT_GE(counts.dropped_frames, source->size() / 2);
    }
  }
}

TEST_F(OniRoundTrip, ALiveCameraStopsAtMaxFramesAndIsNotADataset)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  LiveCameraOptions options;
  options.max_frames = 3;
  const std::unique_ptr<FrameSource> camera = openOpenNi2Camera(oniVirtualCameraUri("castle-simu", 30), {}, options);
  SequenceFrame frame;
  int taken = 0;
  while (camera->next(frame))
    ++taken;
  EXPECT_EQ(taken, 3);
  EXPECT_NE(camera->endReason().find("took the 3 frames asked for"), std::string::npos) << camera->endReason();
  // openDepthSequence() opens datasets, with random access; a camera is a stream and is refused there, by name.
  try {
    openDepthSequence("openni2");
    ADD_FAILURE() << "openDepthSequence(openni2) did not throw";
  } catch (const std::invalid_argument& error) {
    EXPECT_NE(std::string(error.what()).find("openFrameSource"), std::string::npos) << error.what();
  }
}

TEST_F(OniRoundTrip, PclCadTrackTracksTheLiveCameraItFindsAndReportsWhatItDropped)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  const std::unique_ptr<DepthSequence> source = openCastleSimuSequence();
  const std::filesystem::path program = std::filesystem::read_symlink("/proc/self/exe").parent_path() / "pcl_cad_track";
  ASSERT_TRUE(std::filesystem::exists(program)) << program;
  const std::string initial_pose = poseArgument(source->frame(0).ground_truth_camera_from_model->matrix());
  const std::string models = std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) + "/mbt-depth/Castle-simu/Models/";
  const std::string common = " -model " + models + "chateau.cao -model " + models +
                             "cube.cao@-1,0,0,-0.2,0,0,1,0.12,0,1,0,-0.15,0,0,0,1 -intrinsics " +
                             PCL_CAD_TRACKING_DATASETS_DIR + "/castle_simu/depth_camera.yaml -initial_pose " +
                             initial_pose + " -no_auto_init -renderer software";
  // -sequence openni2 opens the first connected camera: the virtual one the environment plugs in, at 10 fps (an idle
  // machine keeps up after the first frame: 37 of 40 tracked, all within 0.6 mm) and at 1000 fps (no machine keeps
  // up). What the test holds on any machine: every frame is tracked or counted as dropped, and a pose that a jump
  // over dropped frames spoils is flagged, never reported as tracking.
  for (const int fps : {10, 1000}) {
    const std::string out = path("live_" + std::to_string(fps));
    const std::string log = out + ".log";
    const std::string command = std::string(oniVirtualCameraEnvironmentVariable()) + "=" +
                                oniVirtualCameraUri("castle-simu", fps) + " " + program.string() +
                                " -sequence openni2" + common + " -out " + out + " > " + log + " 2>&1";
    const int status = std::system(command.c_str());
    std::ifstream log_file(log);
    const std::string output((std::istreambuf_iterator<char>(log_file)), std::istreambuf_iterator<char>());
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << output;
    const std::size_t line_at = output.find("live camera: tracked ");
    ASSERT_NE(line_at, std::string::npos) << output;
    const std::string line = output.substr(line_at, output.find('\n', line_at) - line_at);
    std::printf("%d fps: %s\n", fps, line.c_str());
    int tracked = 0, dropped = 0;
    long long delivered = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "live camera: tracked %d of the %lld frames it delivered meanwhile", &tracked,
                          &delivered),
              2)
        << line;
    // The device frames the run took, 1-based: the stream starts when the camera is opened, and on a loaded machine
    // (the sanitizer stage's parallel tests) a 10 fps frame or more passes before the tracker asks for its first.
    int first_device_frame = 0, last_device_frame = 0;
    const std::size_t device_at = line.find("(device frames ");
    ASSERT_NE(device_at, std::string::npos) << line;
    ASSERT_EQ(std::sscanf(line.c_str() + device_at, "(device frames %d-%d)", &first_device_frame, &last_device_frame),
              2)
        << line;
    const std::size_t dropped_at = line.find("dropped ");
    ASSERT_NE(dropped_at, std::string::npos);
    dropped = std::atoi(line.c_str() + dropped_at + 8);
    EXPECT_EQ(tracked + dropped, delivered) << line;
    EXPECT_NE(line.find("the camera stopped"), std::string::npos) << line;
    if (fps == 1000) {
      EXPECT_GT(dropped, 0) << line; // 40 frames in 40 ms: no tracker takes them all
    }

    // The tracker's state per Castle-simu frame (frames.csv, by timestamp): a pose that is wrong must be flagged.
    std::map<int, std::string> state_of_frame;
    {
      std::ifstream csv(out + "/frames.csv");
      std::string header, record;
      std::getline(csv, header);
      const std::vector<std::string> names = pcl::cad_tracking::test::csvFields(header);
      const auto column = [&](const std::string& name) {
        return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
      };
      while (std::getline(csv, record)) {
        const std::vector<std::string> fields = pcl::cad_tracking::test::csvFields(record);
        if (fields.size() > column("state"))
          state_of_frame[static_cast<int>(std::lround(std::stod(fields[column("timestamp_s")]) * 30.0))] =
              fields[column("tracked")] == "1" ? fields[column("state")] : "failed";
      }
    }
    // Each pose of the trajectory is that of the frame the camera delivered at its timestamp.
    int poses = 0;
    double worst_mm = 0.0;
    for (const TumPose& pose : readTumPoses(out + "/trajectory_tum.txt")) {
      const int frame = pose.frame;
      ASSERT_GE(frame, 0);
      ASSERT_LT(frame, source->size());
      const PoseError error =
          computePoseError(*source->frame(frame).ground_truth_camera_from_model, pose.camera_from_model);
      worst_mm = std::max(worst_mm, error.translation_m * 1e3);
      if (error.translation_m > 0.01) { // lost over a jump of many frames: it must say so
        EXPECT_NE(state_of_frame[frame], "tracking")
            << fps << " fps, frame " << frame << ": " << error.translation_m * 1e3 << " mm off, reported as tracking";
      }
      if (poses == 0) {
        // The first pose is that of the first frame the tracker took: at 10 fps that frame itself; at 1000 fps a
        // frame lasts 1 ms, which the request and the read can take on a busy machine (CI once took the second while
        // another program ran beside it), so within 5 frames of it. (CI's sanitizer stage once took device frame 2
        // first at 10 fps, the machine loaded by the parallel tests: which frame comes first is the machine's.)
        EXPECT_GE(frame, first_device_frame - 1);
        EXPECT_LE(frame, first_device_frame - 1 + (fps == 1000 ? 4 : 0));
        EXPECT_LT(error.translation_m, 1e-3) << "the first frame, tracked from its ground truth";
      }
      ++poses;
    }
    // The trajectory holds every frame taken but the lost ones (frames.csv: "failed" here when not tracked).
    int lost = 0;
    for (const auto& [frame, state] : state_of_frame)
      lost += state == "lost" || state == "failed" ? 1 : 0;
    EXPECT_EQ(poses + lost, tracked);
    std::printf("%d fps: %d poses, worst %.3f mm from the ground truth of their frames\n", fps, poses, worst_mm);

  }
}

TEST_F(OniRoundTrip, PclCadTrackTracksSeveralObjectsOnTheLiveCamera)
{
  if (!castleSimuInstalled())
    GTEST_SKIP() << "visp-images-data is not installed";
  // Castle-simu's two model files as two objects of one scene (the cube stands in the castle's frame), both given
  // frame 0's pose, the virtual camera at 10 fps: the several-object run takes the newest frame as the one-object run
  // does and says what it dropped; a pose that a jump over dropped frames spoils is flagged, never `tracking`.
  const std::unique_ptr<DepthSequence> source = openCastleSimuSequence();
  const std::filesystem::path program = std::filesystem::read_symlink("/proc/self/exe").parent_path() / "pcl_cad_track";
  const std::string initial_pose = poseArgument(source->frame(0).ground_truth_camera_from_model->matrix());
  const std::string models = std::string(PCL_CAD_TRACKING_VISP_DATA_DIR) + "/mbt-depth/Castle-simu/Models/";
  const std::string out = path("live_objects");
  const std::string log = out + ".log";
  const std::string command =
      std::string(oniVirtualCameraEnvironmentVariable()) + "=" + oniVirtualCameraUri("castle-simu", 10) + " " +
      program.string() + " -sequence openni2 -object castle=" + models + "chateau.cao -object cube=" + models +
      "cube.cao@-1,0,0,-0.2,0,0,1,0.12,0,1,0,-0.15,0,0,0,1 -initial_pose castle=" + initial_pose +
      " -initial_pose cube=" + initial_pose + " -no_auto_init -renderer software -intrinsics " +
      PCL_CAD_TRACKING_DATASETS_DIR + "/castle_simu/depth_camera.yaml -out " + out + " > " + log + " 2>&1";
  const int status = std::system(command.c_str());
  std::ifstream log_file(log);
  const std::string output((std::istreambuf_iterator<char>(log_file)), std::istreambuf_iterator<char>());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << output;
  EXPECT_NE(output.find("2 objects tracked together"), std::string::npos) << output;
  const std::size_t line_at = output.find("live camera: tracked ");
  ASSERT_NE(line_at, std::string::npos) << output;
  const std::string line = output.substr(line_at, output.find('\n', line_at) - line_at);
  std::printf("several objects, 10 fps: %s\n", line.c_str());
  int tracked = 0;
  long long delivered = 0;
  ASSERT_EQ(std::sscanf(line.c_str(), "live camera: tracked %d of the %lld frames it delivered meanwhile", &tracked,
                        &delivered),
            2)
      << line;
  const std::size_t dropped_at = line.find("dropped ");
  ASSERT_NE(dropped_at, std::string::npos);
  EXPECT_EQ(tracked + std::atoi(line.c_str() + dropped_at + 8), delivered) << line;
  EXPECT_GT(tracked, 0);
  EXPECT_NE(line.find("the camera stopped"), std::string::npos) << line;

  // Each object's states by Castle-simu frame (frames.csv, by timestamp), and its poses against the ground truth.
  std::map<int, std::map<std::string, std::string>> state_of_frame;
  {
    std::ifstream csv(out + "/frames.csv");
    std::string header, record;
    std::getline(csv, header);
    const std::vector<std::string> names = pcl::cad_tracking::test::csvFields(header);
    const auto column = [&](const std::string& name) {
      return static_cast<std::size_t>(std::find(names.begin(), names.end(), name) - names.begin());
    };
    int rows = 0;
    while (std::getline(csv, record)) {
      const std::vector<std::string> fields = pcl::cad_tracking::test::csvFields(record);
      ASSERT_GT(fields.size(), column("cube_state")) << record;
      const int frame = static_cast<int>(std::lround(std::stod(fields[column("timestamp_s")]) * 30.0));
      state_of_frame[frame]["castle"] = fields[column("castle_state")];
      state_of_frame[frame]["cube"] = fields[column("cube_state")];
      ++rows;
    }
    EXPECT_EQ(rows, tracked); // one row per frame taken
  }
  for (const std::string object : {"castle", "cube"}) {
    int poses = 0, within_1mm = 0;
    for (const TumPose& pose : readTumPoses(out + "/trajectory_" + object + "_tum.txt")) {
      const int frame = pose.frame;
      ASSERT_GE(frame, 0);
      ASSERT_LT(frame, source->size());
      const PoseError error =
          computePoseError(*source->frame(frame).ground_truth_camera_from_model, pose.camera_from_model);
      within_1mm += error.translation_m < 1e-3 ? 1 : 0;
      if (error.translation_m > 0.01) {
        EXPECT_NE(state_of_frame[frame][object], "tracking")
            << object << ", frame " << frame << ": " << error.translation_m * 1e3 << " mm off, reported as tracking";
      }
      ++poses;
    }
    std::printf("several objects, 10 fps: %s %d poses, %d within 1 mm of the ground truth of their frame\n",
                object.c_str(), poses, within_1mm);
    EXPECT_GT(poses, 0) << object;
    EXPECT_GT(within_1mm, 0) << object; // the first frame at least, tracked from its ground truth
  }
}

TEST_F(OniRoundTrip, BadFilesAreInputErrorsNamingThem)
{
  expectInputError([&] { openOniSequence(path("missing.oni")); }, path("missing.oni"));
  expectInputError([&] { openDepthSequence(path("missing.oni")); }, path("missing.oni"));
  const std::string text = write("notes.oni", "this is a text file, not a recording\n");
  expectInputError([&] { openOniSequence(text); }, text);
  const std::string empty = write("empty.oni", std::string());
  expectInputError([&] { openOniSequence(empty); }, empty);
  // A FIFO is refused before it is opened (opening it would wait for a writer).
  const std::string fifo = path("pipe.oni");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_TRUE(pcl::cad_tracking::test::contains(expectInputError([&] { openOniSequence(fifo); }, fifo),
                                                "is a FIFO, not a regular file"));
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

namespace {

/** A record of an ONI file (format 1.0.1.0: 28-byte record headers): where it starts, its type, node, sizes. */
struct OniRecordAt
{
  std::size_t offset;
  std::uint32_t type;
  std::uint32_t fields_bytes;
  std::uint32_t payload_bytes;
};

std::uint32_t
readU32(const std::string& bytes, std::size_t at)
{
  std::uint32_t value = 0;
  for (int i = 3; i >= 0; --i)
    value = value << 8 | static_cast<unsigned char>(bytes[at + static_cast<std::size_t>(i)]);
  return value;
}

void
writeU32(std::string& bytes, std::size_t at, std::uint32_t value)
{
  for (int i = 0; i < 4; ++i)
    bytes[at + static_cast<std::size_t>(i)] = static_cast<char>((value >> (8 * i)) & 0xFF);
}

std::vector<OniRecordAt>
oniRecords(const std::string& bytes)
{
  std::vector<OniRecordAt> records;
  for (std::size_t at = 24; at + 28 <= bytes.size();) {
    const OniRecordAt record{at, readU32(bytes, at + 4), readU32(bytes, at + 12), readU32(bytes, at + 16)};
    records.push_back(record);
    if (record.type == 0x0B)
      break;
    at += record.fields_bytes + record.payload_bytes;
  }
  return records;
}

/** The first record of `type` (and, for properties, named `property`). */
OniRecordAt
oniRecord(const std::string& bytes, std::uint32_t type, const std::string& property = std::string())
{
  for (const OniRecordAt& record : oniRecords(bytes))
    if (record.type == type &&
        (property.empty() || bytes.compare(record.offset + 32, property.size() + 1, property + '\0') == 0))
      return record;
  ADD_FAILURE() << "no record of type " << type << " " << property;
  return OniRecordAt{0, 0, 0, 0};
}

} // namespace

TEST_F(OniRoundTrip, DamagedRecordingsAreRefusedBeforeOniFileReadsThem)
{
  // A small recording (8 x 6 pixels, 3 frames, 16zT as OpenNI's Recorder writes depth) made through OpenNI2 itself.
  std::filesystem::create_directories(dir_ / "tum" / "depth");
  std::ofstream list(path("tum/depth.txt"));
  for (int i = 0; i < 3; ++i) {
    DepthFrame frame(8, 6);
    for (int v = 0; v < 6; ++v)
      for (int u = 0; u < 8; ++u)
        frame.at(u, v) = (u + v + i) % 7 == 0 ? std::nanf("") : 0.8f + 0.01f * static_cast<float>(u * v + i);
    saveDepthPng(path("tum/depth/" + std::to_string(i) + ".png"), frame, 5000.0);
    list << (1.0 + i / 30.0) << " depth/" << i << ".png\n";
  }
  list.close();
  CameraIntrinsics intrinsics;
  intrinsics.width = 8;
  intrinsics.height = 6;
  intrinsics.fx = intrinsics.fy = 10.0;
  intrinsics.cx = 3.5;
  intrinsics.cy = 2.5;
  intrinsics.depth_scale_m_per_unit = 0.0002;
  IntrinsicsSource given;
  given.intrinsics = intrinsics;
  const std::string oni = path("small.oni");
  ASSERT_EQ(recordOni(std::filesystem::absolute(path("tum")).string(), oni, 0, given).frames, 3);
  std::ifstream in(oni, std::ios::binary);
  const std::string intact((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_EQ(intact.compare(0, 4, "NI10"), 0);
  {
    const std::unique_ptr<DepthSequence> played = openOniSequence(oni);
    ASSERT_EQ(played->size(), 3);
    EXPECT_EQ(played->frame(2).depth.width, 8);
  }

  const OniRecordAt node_added = oniRecord(intact, 0x0D);
  const OniRecordAt first_frame = oniRecord(intact, 0x0A);
  const OniRecordAt mode = oniRecord(intact, 0x06, "xnMapOutputMode");
  const OniRecordAt required = oniRecord(intact, 0x03, "oniRequiredFrameSize");
  const OniRecordAt cropping = oniRecord(intact, 0x06, "xnCropping");
  const OniRecordAt pixel_format = oniRecord(intact, 0x03, "oniPixelFormat");
  const std::size_t pixel_format_value = pixel_format.offset + 32 + std::string("oniPixelFormat").size() + 1 + 4;
  const std::size_t first_payload = first_frame.offset + first_frame.fields_bytes;
  const std::size_t mode_value = mode.offset + 32 + std::string("xnMapOutputMode").size() + 1 + 4;
  const std::size_t required_value = required.offset + 32 + std::string("oniRequiredFrameSize").size() + 1 + 4;
  // The node name "Depth" (u32 length 6, 6 bytes), its type, then its codec.
  const std::size_t codec = node_added.offset + 28 + 4 + 6 + 4;
  ASSERT_EQ(intact.compare(codec, 4, "16zT"), 0);

  struct Damage
  {
    std::string name;
    std::function<void(std::string&)> apply;
    std::string expected; // part of the message
  };
  const std::vector<Damage> damages = {
      {"node_count", [](std::string& b) { writeU32(b, 20, 0xFFFFFFFFu); }, "node ids up to 4294967295"},
      {"fields_below_header", [&](std::string& b) { writeU32(b, node_added.offset + 12, 3); }, "bytes of fields"},
      {"payload_beyond_buffer", [&](std::string& b) { writeU32(b, first_frame.offset + 16, 0x7FFFFFFFu); },
       "OpenNI2 reads"},
      {"payload_beyond_file", [&](std::string& b) { writeU32(b, first_frame.offset + 16, 4000000u); },
       "runs past the end of the file"},
      {"no_end_record", [&](std::string& b) { b.resize(first_payload + first_frame.payload_bytes); },
       "without its END record"},
      {"frame_number_gap", [&](std::string& b) { writeU32(b, first_frame.offset + 28 + 8, 2); }, "frame number 2"},
      {"null_codec", [&](std::string& b) { writeU32(b, codec, 0); }, "codec"},
      {"huge_value_table", [&](std::string& b) { b[first_payload] = '\xFF'; b[first_payload + 1] = '\x7F'; },
       "value table of 32767 entries"},
      {"index_beyond_table",
       [&](std::string& b) {
         const std::size_t table = static_cast<unsigned char>(b[first_payload]) |
                                   static_cast<std::size_t>(static_cast<unsigned char>(b[first_payload + 1])) << 8;
         b[first_payload + 2 + 2 * table] = '\xFF';
         b[first_payload + 3 + 2 * table] = '\xFF';
       },
       "indexes entry 65535"},
      {"code_cut_by_the_end", [&](std::string& b) { b[first_payload + first_frame.payload_bytes - 1] = '\xFF'; },
       "ends inside a code"},
      {"resolution_mismatch", [&](std::string& b) { writeU32(b, mode_value, 9); }, "not the 108 of a 9 x 6"},
      {"huge_required_frame_size", [&](std::string& b) { writeU32(b, required_value + 4, 1); },
       "oniRequiredFrameSize states frames of 4294967392 bytes"},
      {"unknown_record_type", [&](std::string& b) { writeU32(b, first_frame.offset + 4, 0x33); }, "unknown type 51"},
      {"bad_magic", [&](std::string& b) { b[first_frame.offset] = 'X'; }, "no NIR magic"},
      // OniFile's string hash indexes its bins with a signed sum of the name's chars: a byte above 0x7F crashed it.
      // Without a cropping state OniFile drops every frame (found by fuzz_depth_oni: a 5 s wait per frame).
      {"no_cropping_state", [&](std::string& b) { b[cropping.offset + 34] = 'i'; }, "cropping state (xnCropping)"},
      {"unknown_depth_pixel_format", [&](std::string& b) { writeU32(b, pixel_format_value, 0xF9000001u); },
       "depth pixel format 4177526785"},
      {"non_ascii_property_name", [&](std::string& b) { b[required.offset + 33] = '\xC7'; }, "not printable ASCII"},
  };
  for (const Damage& damage : damages) {
    std::string bytes = intact;
    damage.apply(bytes);
    const std::string damaged = write(damage.name + ".oni", bytes);
    const InputError error = expectInputError([&] { openOniSequence(damaged); }, damaged);
    EXPECT_NE(std::string(error.what()).find(damage.expected), std::string::npos)
        << damage.name << ": " << error.what();
    EXPECT_NE(std::string(error.what()).find("at byte "), std::string::npos) << damage.name << ": " << error.what();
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
