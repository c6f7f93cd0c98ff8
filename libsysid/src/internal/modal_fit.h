// FitWithFixedPoles (sysid/input_matrices.h) on the identification's view of a record (u / s_u
// and y / s_y with their means removed, internal/affine_signal.h), without copies of it.
#ifndef SYSID_INTERNAL_MODAL_FIT_H_
#define SYSID_INTERNAL_MODAL_FIT_H_

#include <Eigen/Dense>

#include "internal/affine_signal.h"
#include "sysid/input_matrices.h"

namespace sysid::internal {

ModalFitResult FitWithFixedPoles(const Eigen::VectorXcd& poles, const AffineSignal& u,
                                 const AffineSignal& y, const InputMatricesOptions& options = {});

}  // namespace sysid::internal

#endif  // SYSID_INTERNAL_MODAL_FIT_H_
