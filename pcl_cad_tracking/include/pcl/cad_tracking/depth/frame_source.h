#pragma once

#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>

#include <Eigen/Geometry>

#include <optional>
#include <string>

namespace pcl {
namespace cad_tracking {

/** \brief One frame of a depth stream, as FrameSource::next() and DepthSequence::frame() hand it out.
 *
 * A frame whose depth could not be read is still a frame (its index, timestamp and whatever the reader knows without
 * the file), with an empty `depth` and `read_error` saying why: a stream goes on past one unreadable file. */
struct SequenceFrame
{
  int index = 0;            ///< 0-based position in the stream
  double timestamp_s = 0.0; ///< capture time in seconds; its origin depends on the source (see each reader)
  DepthFrame depth;         ///< depth in metres, NaN where missing; all NaN is a valid frame, not an error
  /** \brief The depth camera's pose for this frame, camera_from_model, where the source has ground truth. */
  std::optional<Eigen::Isometry3d> ground_truth_camera_from_model;
  std::string path; ///< the file (or device) the depth came from
  /** \brief Empty when `depth` was read; otherwise why it could not be (the reader's InputError), `depth` empty. */
  std::string read_error;

  /** \brief The depth was read (read_error is empty). */
  bool readable() const
  {
    return read_error.empty();
  }
};

/** \brief A stream of depth frames from one depth camera: what the tracking loop (TrackingLoop, tracker/) reads.
 *
 * Every reader implements it: the dataset readers (DepthSequence, io/depth_sequence.h, which add random access by
 * index on top) and the live OpenNI2 camera (openOpenNi2Camera(), io/oni_io.h, which has no length and no way back).
 * The end of the stream is next() returning false, not an exception; endReason() then says why. A new kind of source
 * plugs into the loop by implementing this interface, nothing else. */
class FrameSource
{
public:
  virtual ~FrameSource() = default;

  /** \brief A short label for tables and file names, e.g. "castle-simu" or "openni2". */
  virtual std::string name() const = 0;

  /** \brief Intrinsics of the depth images, pixel centres at integers; depth_scale_m_per_unit is the metres per raw
   * unit of the sensor (the depth in SequenceFrame::depth is already in metres). */
  virtual CameraIntrinsics intrinsics() const = 0;

  /** \brief The number of frames the stream holds from its first, when known (a dataset); std::nullopt for a stream
   * without a fixed length (a live camera, which ends when it stops delivering). */
  virtual std::optional<int> length() const = 0;

  /** \brief True for a source that runs on its own clock (a connected camera): frames it delivers while the reader is
   * busy are dropped, so the time a reader spends per frame decides which frames it sees. */
  virtual bool isLive() const
  {
    return false;
  }

  /** \brief A known pose of the depth camera at the first frame, camera_from_model, to start tracking from. */
  virtual std::optional<Eigen::Isometry3d> initialCameraFromModel() const = 0;

  /** \brief True when at least one frame carries a ground-truth pose. */
  virtual bool hasGroundTruth() const = 0;

  /** \brief Reads the next frame into `frame` (its buffers reused where the reader can).
   * \return false at the end of the stream (`frame` is then unspecified and endReason() says why); true for a frame,
   *         which may be unreadable (SequenceFrame::read_error): one bad file does not end a stream. */
  virtual bool next(SequenceFrame& frame) = 0;

  /** \brief Why next() returned false (e.g. "the camera delivered no frame for 3 s"); empty before that. */
  virtual std::string endReason() const = 0;
};

} // namespace cad_tracking
} // namespace pcl
