// Explicit instantiation of Eigen's svd decompositions for the whole project
// (eigen_instances.h says why).
#include "eigen_instances.h"

FLAPKIT_EIGEN_SVD_INSTANCES()
