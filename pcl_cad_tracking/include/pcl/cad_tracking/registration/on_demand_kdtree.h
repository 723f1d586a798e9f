#pragma once

#include <pcl/common/point_tests.h>
#include <pcl/memory.h>
#include <pcl/search/kdtree.h>

#include <limits>

#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief A pcl::search::KdTree that builds its index on the first search after setInputCloud(), not in it.
 *
 * pcl::Registration hands every new target to its search tree; projective association never searches it, and
 * building a FLANN index over a 640 x 480 rendered cloud costs tens of milliseconds per frame. With this tree the
 * index is built only when something searches, such as getFitnessScore(). Non-finite query points find nothing, and
 * a cloud without a finite point gives an empty index (FLANN would refuse it with an error message); nearestKSearch()
 * then returns 0 with no index and a single squared distance of +inf, which keeps pcl::Registration's own
 * getFitnessScore() loop, which reads that distance unchecked, right for organized clouds with NaN points.
 *
 * Like pcl::search::KdTree, not safe to search from several threads before the first search has returned. */
template <typename PointT>
class OnDemandKdTree : public pcl::search::KdTree<PointT>
{
public:
  using Ptr = shared_ptr<OnDemandKdTree<PointT>>;
  using ConstPtr = shared_ptr<const OnDemandKdTree<PointT>>;
  using Base = pcl::search::KdTree<PointT>;
  using typename Base::IndicesConstPtr;
  using typename Base::PointCloudConstPtr;
  using Base::nearestKSearch;
  using Base::radiusSearch;

  OnDemandKdTree() : Base(true) {}

  void setInputCloud(const PointCloudConstPtr& cloud, const IndicesConstPtr& indices = IndicesConstPtr()) override
  {
    this->input_ = cloud;
    this->indices_ = indices;
    built_ = false;
    has_points_ = false;
  }

  int nearestKSearch(const PointT& point, int k, pcl::Indices& k_indices,
                     std::vector<float>& k_sqr_distances) const override
  {
    if (!pcl::isFinite(point) || !ensureBuilt()) {
      // pcl::Registration::getFitnessScore() reads the first distance without looking at the count: +inf makes it
      // skip the point (no max_range admits it) instead of counting a stale distance from an earlier query.
      k_indices.clear();
      k_sqr_distances.assign(1, std::numeric_limits<float>::infinity());
      return 0;
    }
    return Base::nearestKSearch(point, k, k_indices, k_sqr_distances);
  }

  int radiusSearch(const PointT& point, double radius, pcl::Indices& k_indices, std::vector<float>& k_sqr_distances,
                   unsigned int max_nn = 0) const override
  {
    if (!pcl::isFinite(point) || !ensureBuilt()) {
      k_indices.clear();
      k_sqr_distances.clear();
      return 0;
    }
    return Base::radiusSearch(point, radius, k_indices, k_sqr_distances, max_nn);
  }

  /** \brief Whether the index exists (a search happened since the last setInputCloud()). */
  bool isBuilt() const
  {
    return built_;
  }

private:
  /** Builds the index if needed; false when the cloud has no finite point to index. */
  bool ensureBuilt() const
  {
    if (built_)
      return has_points_;
    built_ = true;
    if (!this->input_)
      return false;
    if (this->indices_) {
      for (const auto index : *this->indices_)
        if (pcl::isFinite((*this->input_)[static_cast<std::size_t>(index)])) {
          has_points_ = true;
          break;
        }
    } else {
      for (const PointT& point : this->input_->points)
        if (pcl::isFinite(point)) {
          has_points_ = true;
          break;
        }
    }
    if (has_points_)
      const_cast<OnDemandKdTree*>(this)->Base::setInputCloud(this->input_, this->indices_);
    return has_points_;
  }

  mutable bool built_ = false;
  mutable bool has_points_ = false;
};

} // namespace cad_tracking
} // namespace pcl
