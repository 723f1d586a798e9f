#pragma once

#include <pcl/cad_tracking/registration/icp_settings.h>
#include <pcl/memory.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/correspondence_rejection.h>

#include <Eigen/Core>

#include <cstddef>

namespace pcl {
namespace registration {
class CorrespondenceRejectorSurfaceNormal;
} // namespace registration

namespace cad_tracking {

/** \brief Rejects a pair when the angle between its source and target normals is greater than a threshold in
 * degrees (Korkalo & Kahn 2016 and KinectFusion use 20 degrees).
 *
 * Exactly: a pair is kept when angle(n_s, n_t) <= getMaximumAngleDeg(), the angle in [0, 180] degrees between the
 * two normals as vectors (evaluated as n_s . n_t >= cos(max) |n_s| |n_t| in double, so the normals need not be unit
 * length). Anti-parallel normals (180 degrees) are rejected for any threshold below 180; pairs with a NaN, infinite
 * or zero normal, or with an index outside the clouds, are rejected.
 *
 * Why not pcl::registration::CorrespondenceRejectorSurfaceNormal (PCL 1.13)? Its decision is right for unit normals
 * (it keeps n_s . n_t > threshold, so anti-parallel and NaN normals are rejected), but:
 *  - setThreshold() takes a COSINE: setThreshold(20) rejects everything, and the default threshold 1.0 rejects every
 *    pair of unit normals, identical ones included (n_s . n_t > 1 fails), silently;
 *  - it compares the raw dot product, so normals that are not unit length change the angle it tests (normals of
 *    length 3 at 21 degrees pass a cos(20 degrees) threshold);
 *  - it needs initializeDataContainer<PointT, NormalT>() and then setInputNormals<PointT, NormalT>() and
 *    setTargetNormals<PointT, NormalT>() (setInputSource / setInputTarget are not used by the decision). Without the
 *    container the setters print an error and getRemainingCorrespondences() leaves its output untouched; with the
 *    container but without normals it dereferences a null pointer (an assert in debug builds);
 *  - its getters getInputSource<PointT>() / getInputTarget<PointT>() do not compile when used (`return;` in a
 *    function returning a pointer), and getInputNormals<NormalT>() casts to DataContainer<PointXYZ, NormalT> whatever
 *    the container's type;
 *  - its PCLPointCloud2 path (what pcl::IterativeClosestPoint feeds) allocates DataContainer<PointXYZ, Normal> but
 *    its setInputSource<PointXYZ>() casts it to DataContainer<PointXYZ, PointNormal>, a different type (it works only
 *    because the layouts coincide); after a user's initializeDataContainer<PointNormal, PointNormal>() that path
 *    stores pcl::Normal clouds where PointNormal points are read.
 * It does work with PointNormal clouds in a custom loop when initializeDataContainer, setInputNormals and
 * setTargetNormals all use <PointNormal, PointNormal> and the transformed source is re-set after each update;
 * setSurfaceNormalRejectorMaximumAngleDeg() configures it from degrees.
 *
 * Usage inside a registration loop: setInputSource(cloud) with the source as moved by the current estimate (its
 * normals rotated), setInputTarget(cloud) with the target (the point type is deduced, or given explicitly as in PCL's
 * rejectors: setInputSource<PointT>(cloud)); index_query indexes the source, index_match the target. Any point type
 * with normal_x, normal_y, normal_z works; the clouds are held by pointer, not copied. */
class PCL_EXPORTS CorrespondenceRejectorNormalAngle : public pcl::registration::CorrespondenceRejector
{
public:
  using Ptr = shared_ptr<CorrespondenceRejectorNormalAngle>;
  using ConstPtr = shared_ptr<const CorrespondenceRejectorNormalAngle>;

  CorrespondenceRejectorNormalAngle();

  /** \brief The largest angle between the normals of a kept pair.
   * \param[in] max_angle_deg degrees, in [0, 180] (default 20); 180 keeps every pair with valid normals
   * \throws std::invalid_argument outside [0, 180] or NaN */
  void setMaximumAngleDeg(double max_angle_deg);

  /** \brief The threshold in degrees (see setMaximumAngleDeg()). */
  double getMaximumAngleDeg() const
  {
    return max_angle_deg_;
  }

  /** \brief The source cloud whose normals index_query refers to, already moved by the current estimate. The point
   * type is deduced (setInputSource(cloud)) or given as in PCL's rejectors (setInputSource<PointT>(cloud)).
   * \param[in] cloud a cloud with normal_x, normal_y, normal_z; held, not copied */
  template <typename PointT> void setInputSource(const shared_ptr<const pcl::PointCloud<PointT>>& cloud)
  {
    source_normals_ = makeNormalCloud<PointT>(cloud);
  }

  /** \brief setInputSource() for a non-const cloud pointer. */
  template <typename PointT> void setInputSource(const shared_ptr<pcl::PointCloud<PointT>>& cloud)
  {
    source_normals_ = makeNormalCloud<PointT>(cloud);
  }

  /** \brief The target cloud whose normals index_match refers to; the point type is deduced or given as for
   * setInputSource().
   * \param[in] cloud a cloud with normal_x, normal_y, normal_z; held, not copied */
  template <typename PointT> void setInputTarget(const shared_ptr<const pcl::PointCloud<PointT>>& cloud)
  {
    target_normals_ = makeNormalCloud<PointT>(cloud);
  }

  /** \brief setInputTarget() for a non-const cloud pointer. */
  template <typename PointT> void setInputTarget(const shared_ptr<pcl::PointCloud<PointT>>& cloud)
  {
    target_normals_ = makeNormalCloud<PointT>(cloud);
  }

  /** \brief Keeps the pairs whose normals are at most getMaximumAngleDeg() apart.
   * \param[in] original_correspondences pairs (index_query into the source, index_match into the target)
   * \param[out] remaining_correspondences the kept pairs, in their original order; empty (with an error message) if
   *             a cloud was not set */
  void getRemainingCorrespondences(const pcl::Correspondences& original_correspondences,
                                   pcl::Correspondences& remaining_correspondences) override;

  bool requiresSourceNormals() const override
  {
    return true;
  }

  /** \brief PCLPointCloud2 form of setInputSource() (used by pcl::IterativeClosestPoint); converts to pcl::Normal. */
  void setSourceNormals(pcl::PCLPointCloud2::ConstPtr cloud2) override;

  bool requiresTargetNormals() const override
  {
    return true;
  }

  /** \brief PCLPointCloud2 form of setInputTarget(); converts to pcl::Normal. */
  void setTargetNormals(pcl::PCLPointCloud2::ConstPtr cloud2) override;

protected:
  void applyRejection(pcl::Correspondences& correspondences) override
  {
    getRemainingCorrespondences(*input_correspondences_, correspondences);
  }

private:
  /** Read access to the normals of a cloud of any point type. */
  class NormalCloud
  {
  public:
    virtual ~NormalCloud() = default;
    virtual std::size_t size() const = 0;
    virtual Eigen::Vector3f normal(std::size_t index) const = 0;
  };

  template <typename PointT> class NormalCloudOf : public NormalCloud
  {
  public:
    explicit NormalCloudOf(const typename pcl::PointCloud<PointT>::ConstPtr& cloud)
        : cloud_(cloud)
    {}
    std::size_t size() const override
    {
      return cloud_->size();
    }
    Eigen::Vector3f normal(std::size_t index) const override
    {
      const PointT& point = (*cloud_)[index];
      return {point.normal_x, point.normal_y, point.normal_z};
    }

  private:
    typename pcl::PointCloud<PointT>::ConstPtr cloud_;
  };

  template <typename PointT>
  static shared_ptr<const NormalCloud> makeNormalCloud(const typename pcl::PointCloud<PointT>::ConstPtr& cloud)
  {
    static_assert(pcl::traits::has_normal_v<PointT>, "the point type needs normal_x, normal_y, normal_z");
    if (!cloud)
      return nullptr;
    return std::make_shared<const NormalCloudOf<PointT>>(cloud);
  }

  double max_angle_deg_ = IcpSettings().max_angle_deg; ///< the paper's gate, as ProjectiveIcp's default
  double min_cosine_ = 0.0; ///< cos(max_angle_deg_), set by the constructor
  shared_ptr<const NormalCloud> source_normals_;
  shared_ptr<const NormalCloud> target_normals_;
};

/** \brief Configures PCL's stock rejector from degrees: setThreshold(cos(max_angle_deg)). PCL then keeps a pair when
 * n_s . n_t > cos(max_angle_deg), which is "angle < max_angle_deg" for unit normals (strict, unlike
 * CorrespondenceRejectorNormalAngle's "<="); its data container must still be initialised and fed (see above).
 * \param[in,out] rejector the rejector to configure
 * \param[in] max_angle_deg degrees, in [0, 180]
 * \throws std::invalid_argument outside [0, 180] or NaN */
PCL_EXPORTS void
setSurfaceNormalRejectorMaximumAngleDeg(pcl::registration::CorrespondenceRejectorSurfaceNormal& rejector,
                                        double max_angle_deg);

} // namespace cad_tracking
} // namespace pcl
