// Explicit instantiation of Eigen's real eigen decompositions for the whole project
// (eigen_instances.h says why).
#include "eigen_instances.h"

FLAPKIT_EIGEN_REAL_EIGEN_INSTANCES()
