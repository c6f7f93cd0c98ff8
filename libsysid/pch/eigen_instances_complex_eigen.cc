// Explicit instantiation of Eigen's complex eigen decompositions for the whole project
// (eigen_instances.h says why).
#include "eigen_instances.h"

FLAPKIT_EIGEN_COMPLEX_EIGEN_INSTANCES()
