// Explicit instantiation of Eigen's solver decompositions for the whole project
// (eigen_instances.h says why).
#include "eigen_instances.h"

FLAPKIT_EIGEN_SOLVER_INSTANCES()
