#include <pcl/cad_tracking/registration/correspondence_estimation_projective.h>

#ifndef PCL_NO_PRECOMPILE
#include <pcl/cad_tracking/registration/impl/correspondence_estimation_projective.hpp>
#include <pcl/cad_tracking/registration/point_types.h>
#include <pcl/impl/instantiate.hpp>
#include <pcl/point_types.h>

// Source and target of one type, as ProjectiveIcp (PCL 1.13's CorrespondenceEstimationBase needs that).
#define PCL_INSTANTIATE_CorrespondenceEstimationProjective(T)                                                       \
  template class PCL_EXPORTS pcl::cad_tracking::CorrespondenceEstimationProjective<T, T, float>;                  \
  template class PCL_EXPORTS pcl::cad_tracking::CorrespondenceEstimationProjective<T, T, double>;
PCL_INSTANTIATE(CorrespondenceEstimationProjective, PCL_CAD_TRACKING_POINT_NORMAL_TYPES)
#endif // PCL_NO_PRECOMPILE
