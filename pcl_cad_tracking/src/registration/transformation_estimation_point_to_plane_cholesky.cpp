#include <pcl/cad_tracking/registration/transformation_estimation_point_to_plane_cholesky.h>

#ifndef PCL_NO_PRECOMPILE
#include <pcl/cad_tracking/registration/impl/transformation_estimation_point_to_plane_cholesky.hpp>
#include <pcl/cad_tracking/registration/point_types.h>
#include <pcl/impl/instantiate.hpp>
#include <pcl/point_types.h>

// Source and target of one type, as ProjectiveIcp, which owns it.
#define PCL_INSTANTIATE_TransformationEstimationPointToPlaneCholesky(T)                                             \
  template class PCL_EXPORTS pcl::cad_tracking::TransformationEstimationPointToPlaneCholesky<T, T, float>;        \
  template class PCL_EXPORTS pcl::cad_tracking::TransformationEstimationPointToPlaneCholesky<T, T, double>;
PCL_INSTANTIATE(TransformationEstimationPointToPlaneCholesky, PCL_CAD_TRACKING_POINT_NORMAL_TYPES)
#endif // PCL_NO_PRECOMPILE
