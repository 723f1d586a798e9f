#pragma once

#include <pcl/memory.h>
#include <pcl/cad_tracking/camera/camera_intrinsics.h>
#include <pcl/cad_tracking/depth/depth_frame.h>
#include <pcl/cad_tracking/depth/object_id_image.h>
#include <pcl/cad_tracking/initialization/support_plane.h>
#include <pcl/cad_tracking/model/triangle_mesh.h>
#include <pcl/cad_tracking/tracker/depth_tracker.h>

#include <Eigen/Geometry>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief Tracks several objects in one depth stream, each with its own model, pose and state: CadModelTracker's
 * loop with the frame explained by all of them at once.
 *
 * Per raw frame: the raw depth is preprocessed once (filters, pyramid, normals) for every object; all objects that
 * have a pose are rendered in one pass into one depth buffer with a per-pixel object id (the nearest surface wins, so
 * objects hide each other as they do in the scene), and the rendered pyramid carries the ids down its levels; then
 * each object's ICP runs on its own pixels only (PixelOwnership): it pairs with its own rendered surface, and no raw
 * pixel another object owns is its source, so an object partly hidden by another is not pulled onto the one in front,
 * and two objects that touch do not slide onto each other. Each object's frame is then checked as CadModelTracker
 * checks it (coverage of its own visible surface, free space on its own pixels, held directions) and gets its own
 * TrackingReport and TrackingState.
 *
 * Objects are aligned one after another, the one tracked confidently with the most inliers on the last frame first;
 * once one is tracked confidently on a frame, the scene motion it measured is the later objects' starting guess
 * (setSceneMotionPrior(), on by default), so that a direction an object's own pixels leave unconstrained (a small
 * cube seen on two faces) is held at the scene's motion, not at no motion in the camera while the camera moves.
 *
 * An object whose frame fails is held where it was in the scene rather than in the camera (setHoldLostObjectsInTheScene(),
 * on by default): its held pose follows the scene's motion that the objects tracked confidently on that frame measured
 * (the most-inlier one's, when all of them agree within 3 mm and 1 degree; otherwise it is kept as it was). A moving
 * camera over a static table is the common case, and an object lost behind another for a while then comes back into
 * view near its pose, not where the camera last saw it; it still reports `lost` until its own pixels track it again.
 *
 * An object without a pose (before reset(), or after clearPose()) is not rendered and reports `lost` with the reason
 * "no pose"; it owns no pixel, so it cannot hide the others. An object whose frame fails keeps its pose and stays in
 * the render: its pixels are still its own (a hand in front of it, a frame without its depth), and giving them to its
 * neighbours is what would make them slide. While one object has a pose it runs CadModelTracker's stages exactly
 * (ownership would change nothing, test_object_ownership, and the id passes would only cost time).
 *
 * A support surface (setSupportPlane(), findSupportPlane()) is one more surface of the joint render: a static plane
 * (the table) drawn into the same depth and id buffers, so that it hides what lies below it, and the raw pixels
 * that agree with it where it owns the render are its own (PixelOwnership), no object's source: an object standing
 * on it is not pulled into it, and its pixels are not clutter to a search for an object not yet tracked. (Raw points
 * near the plane on an object's own pixels stay that object's: a thin part lying on the table, the castle's floor
 * plate, would otherwise lose its pixels; taking them away doubled the castle's ADD-S on objects3, docs/ACCURACY.md.) It is not aligned by ICP (three of its six degrees of
 * freedom are not observable); each frame it follows the scene motion the most confident object measured and is then
 * refitted by least squares to the raw points it owns.
 *
 * Not thread-safe; one tracker per thread. With the VTK renderer backend it starts Xvfb when no DISPLAY is set. */
class MultiObjectTracker
{
public:
  using Ptr = pcl::shared_ptr<MultiObjectTracker>;
  using ConstPtr = pcl::shared_ptr<const MultiObjectTracker>;

  /** \brief One object of the scene: a name for reports and file names, and its model (metres, its own frame). */
  struct Object
  {
    std::string name;
    TriangleMesh model;
  };

  /** \throws std::invalid_argument for no objects, an empty model, two objects of one name, a name that is empty or
   *  holds a character outside [A-Za-z0-9_.-] (names become file names), or intrinsics that fail
   *  CameraIntrinsics::validate() */
  MultiObjectTracker(const std::vector<Object>& objects, const CameraIntrinsics& intrinsics,
                     const TrackerOptions& options = TrackerOptions());
  ~MultiObjectTracker();
  MultiObjectTracker(const MultiObjectTracker&) = delete;
  MultiObjectTracker& operator=(const MultiObjectTracker&) = delete;

  std::size_t numObjects() const;
  const std::string& name(std::size_t object) const;
  /** \brief The object as given to the constructor: its name and model.
   * \throws std::out_of_range for an index beyond numObjects() */
  const Object& object(std::size_t object) const;
  /** \brief The index of the object called `name`; numObjects() when there is none. */
  std::size_t find(const std::string& name) const;

  /** \brief Sets the pose object `object` starts from at the next frame (initialization, relocalization, a reset to
   * ground truth): it is rendered there.
   * \throws std::out_of_range for an index beyond numObjects(); std::invalid_argument for a non-finite pose */
  void reset(std::size_t object, const Eigen::Isometry3d& camera_from_object);
  /** \brief As reset(), for a pose nothing has confirmed yet (a search's): the object is on probation, reported
   * `uncertain` rather than `tracking`, until on 3 frames in a row it has moved with the scene (at its centre within
   * 3 mm and 1 degree of the motion the most confident object not on probation measured). Disagreeing on 3 frames in
   * a row, it is a look-alike moving against the scene (a hand, a box carried past, a view of another object that
   * matched): its pose is cleared and it reports lost. With no other object tracked confidently to compare with, 3
   * frames in a row tracked confidently end the probation. Searches find look-alikes: on objects3 an 8 cm cube was
   * found on the crossing box and reported `tracking` (docs/ACCURACY.md).
   * \throws as reset() */
  void resetUnconfirmed(std::size_t object, const Eigen::Isometry3d& camera_from_object);
  /** \brief Whether the object's pose is on probation (resetUnconfirmed() and not confirmed yet). */
  bool onProbation(std::size_t object) const;

  /** \brief Takes the object's pose away: it is not rendered and reports lost until reset().
   * \throws std::out_of_range for an index beyond numObjects() */
  void clearPose(std::size_t object);
  bool hasPose(std::size_t object) const;
  /** \brief camera_from_object after the last frame or reset() (the identity while it has no pose). */
  const Eigen::Isometry3d& pose(std::size_t object) const;

  /** \brief Whether an object whose frame fails follows the scene's motion the others measured (true, the default)
   * or keeps its camera_from_object (false: as CadModelTracker keeps its pose). */
  void setHoldLostObjectsInTheScene(bool hold);

  /** \brief Whether the objects after the first one tracked confidently on a frame start their ICP from the scene
   * motion that one measured (true, the default) or from no motion (false: each as CadModelTracker starts). */
  void setSceneMotionPrior(bool use);

  /** \brief What the support plane did on the last frame. */
  struct SupportPlaneReport
  {
    enum class Update
    {
      none,             ///< no plane on this frame (none set, or the search has not found one yet)
      found,            ///< found on this frame by findSupportPlane(), rendered from this frame on
      refitted,         ///< refitted to the raw points it owns
      moved_with_scene, ///< too few of its points agreed: moved by the scene motion alone
      kept,             ///< neither: kept as it was in the camera
    };
    Update update = Update::none;
    /** After this frame, in its camera frame: a x + b y + c z + d = 0, unit normal towards the camera (d > 0). */
    Eigen::Vector4d plane_camera = Eigen::Vector4d::Zero();
    std::size_t fitted_points = 0; ///< raw points of the refit (or of RANSAC when found)
    double rms_m = 0.0;            ///< their RMS distance to the plane
    std::string note;              ///< why a pending search found nothing, or why a refit was not taken
  };

  /** \brief Renders the plane (a, b, c, d), a x + b y + c z + d = 0 in the camera frame of the next frame (metres),
   * with every frame as the support surface; it replaces any plane set or pending. A plane (given or found) that cuts
   * more than 1 cm into an object with a pose, checked at the next frame and whenever an object is reset, is dropped
   * and searched for instead (findSupportPlane()), so that no plane hides an object it is not the support of.
   * \throws std::invalid_argument for a non-finite plane or a zero normal */
  void setSupportPlane(const Eigen::Vector4d& plane_camera);
  /** \brief Looks for the support plane at the next frame on which an object has a pose (findSupportPlane() on the
   * raw pixels that no object with a pose covers; before any object has one, a large face of an object not yet
   * found would pass for the table), and again every 15 frames until one is found. A plane that cuts more than 1 cm into an object with
   * a pose is not its support: it is taken out with its pixels and the next largest tried, three in all. Found, it
   * is rendered from that frame on. */
  void findSupportPlane(const SupportPlaneSearchOptions& options = SupportPlaneSearchOptions());
  void clearSupportPlane();
  bool hasSupportPlane() const;
  /** \brief The plane after the last frame (or as set), camera frame; zero when there is none. */
  const Eigen::Vector4d& supportPlane() const;
  const SupportPlaneReport& lastSupportPlaneReport() const;
  /** \brief The id lastRenderedIds() gives the support plane's pixels: numObjects(). */
  std::size_t supportPlaneId() const;

  /** \brief Tracks one raw frame (metres, NaN = missing, the intrinsics' size): reports[k] is object k's, resized to
   * numObjects(). A frame that cannot be used at all (wrong size, no valid depth) is a failed frame for every object,
   * with the same reason. Reports reused from frame to frame keep their capacity. */
  void track(const DepthFrame& raw_depth, std::vector<TrackingReport>& reports);

  /** \brief The joint render of the last track() (at the poses the frame started from) and its object ids: what an
   * overlay or a relocalization of one object on the pixels the others do not explain needs. The support plane's
   * pixels, when one is rendered, have the id supportPlaneId(). */
  const DepthFrame& lastRenderedDepth() const;
  const ObjectIdImage& lastRenderedIds() const;

  const CameraIntrinsics& intrinsics() const;
  const TrackerOptions& options() const;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

} // namespace cad_tracking
} // namespace pcl
