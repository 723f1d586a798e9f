#include <pcl/cad_tracking/registration/projective_icp.h>

#ifndef PCL_NO_PRECOMPILE
#include <pcl/cad_tracking/registration/impl/projective_icp.hpp>
#include <pcl/cad_tracking/registration/point_types.h>
#include <pcl/impl/instantiate.hpp>
#include <pcl/point_types.h>

// Source and target of one type: PCL 1.13's CorrespondenceEstimationBase does not compile for two types (its
// constructor makes the source kd-tree of the target's type).
#define PCL_INSTANTIATE_ProjectiveIcp(T) template class PCL_EXPORTS pcl::cad_tracking::ProjectiveIcp<T, T, float>;
PCL_INSTANTIATE(ProjectiveIcp, PCL_CAD_TRACKING_POINT_NORMAL_TYPES)
#endif // PCL_NO_PRECOMPILE
