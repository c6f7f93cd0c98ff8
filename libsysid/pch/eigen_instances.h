// Eigen's dense decompositions, instantiated once for the whole project (docs/build.md).
//
// A file that uses Eigen::EigenSolver<MatrixXd>, a Schur form or an SVD instantiates and
// optimises that decomposition itself: in libsysid/src/margins.cc that was 36 of its 50 s of
// compile time. The declarations below ("extern template") say that these instantiations exist
// elsewhere: in eigen_instances_*.cc beside this header, compiled once into the library
// sysid_eigen (libsysid/CMakeLists.txt).
//
// Every project target includes this header through its precompiled header (CMakeLists.txt,
// flapkit_pch); no source file includes it. It changes how long a build takes, not what it
// computes: with precompiled headers off (FLAPKIT_PCH=OFF) every file instantiates the same
// code itself. Only member functions with exactly these template arguments are covered: a
// decomposition computed from an expression (EigenSolver<MatrixXd>(A * B)) is still
// instantiated where it is used. Add an entry only together with its use; the linker names what
// is missing.
#ifndef FLAPKIT_PCH_EIGEN_INSTANCES_H_
#define FLAPKIT_PCH_EIGEN_INSTANCES_H_

#include <Eigen/Dense>

// The heavy entry points of the decompositions the project uses, as named by the linker: the
// out-of-line member functions that do the work (compute, computeInPlace, ...). Each is a
// function, not a whole class: explicitly instantiating the classes compiled every member and
// took 143 s against 104 s for these (docs/build.md). The inline members (constructors,
// accessors, solve) stay with their callers. Grouped by the eigen_instances_*.cc that defines
// them.
#define FLAPKIT_EIGEN_REAL_EIGEN_INSTANCES(X)                                                   \
  X template Eigen::EigenSolver<Eigen::MatrixXd>&                                              \
  Eigen::EigenSolver<Eigen::MatrixXd>::compute<Eigen::MatrixXd>(                               \
      const Eigen::EigenBase<Eigen::MatrixXd>&, bool);                                         \
  X template Eigen::EigenSolver<Eigen::MatrixXd>::EigenvectorsType                             \
  Eigen::EigenSolver<Eigen::MatrixXd>::eigenvectors() const;                                   \
  X template Eigen::RealSchur<Eigen::MatrixXd>&                                                \
  Eigen::RealSchur<Eigen::MatrixXd>::compute<Eigen::MatrixXd>(                                 \
      const Eigen::EigenBase<Eigen::MatrixXd>&, bool);                                         \
  X template void Eigen::HessenbergDecomposition<Eigen::MatrixXd>::_compute(                   \
      Eigen::MatrixXd&, Eigen::HessenbergDecomposition<Eigen::MatrixXd>::CoeffVectorType&,     \
      Eigen::RowVectorXd&);                                                                     \
  X template Eigen::GeneralizedEigenSolver<Eigen::MatrixXd>&                                   \
  Eigen::GeneralizedEigenSolver<Eigen::MatrixXd>::compute(const Eigen::MatrixXd&,              \
                                                          const Eigen::MatrixXd&, bool);       \
  X template Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>&                                   \
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>::compute<Eigen::MatrixXd>(                    \
      const Eigen::EigenBase<Eigen::MatrixXd>&, int);

#define FLAPKIT_EIGEN_COMPLEX_EIGEN_INSTANCES(X)                                                \
  X template Eigen::ComplexEigenSolver<Eigen::MatrixXcd>&                                      \
  Eigen::ComplexEigenSolver<Eigen::MatrixXcd>::compute<Eigen::MatrixXcd>(                      \
      const Eigen::EigenBase<Eigen::MatrixXcd>&, bool);                                        \
  X template Eigen::ComplexSchur<Eigen::MatrixXcd>&                                            \
  Eigen::ComplexSchur<Eigen::MatrixXcd>::compute<Eigen::MatrixXcd>(                            \
      const Eigen::EigenBase<Eigen::MatrixXcd>&, bool);                                        \
  X template Eigen::ComplexSchur<Eigen::MatrixXd>&                                             \
  Eigen::ComplexSchur<Eigen::MatrixXd>::compute<Eigen::MatrixXd>(                              \
      const Eigen::EigenBase<Eigen::MatrixXd>&, bool);                                         \
  X template void Eigen::HessenbergDecomposition<Eigen::MatrixXcd>::_compute(                  \
      Eigen::MatrixXcd&, Eigen::HessenbergDecomposition<Eigen::MatrixXcd>::CoeffVectorType&,   \
      Eigen::RowVectorXcd&);

#define FLAPKIT_EIGEN_SVD_INSTANCES(X)                                                          \
  X template Eigen::JacobiSVD<Eigen::MatrixXd>& Eigen::JacobiSVD<Eigen::MatrixXd>::compute(    \
      const Eigen::MatrixXd&, unsigned int);                                                   \
  X template Eigen::JacobiSVD<Eigen::MatrixXcd>& Eigen::JacobiSVD<Eigen::MatrixXcd>::compute(  \
      const Eigen::MatrixXcd&, unsigned int);                                                  \
  X template Eigen::BDCSVD<Eigen::MatrixXd>& Eigen::BDCSVD<Eigen::MatrixXd>::compute(          \
      const Eigen::MatrixXd&, unsigned int);

#define FLAPKIT_EIGEN_SOLVER_INSTANCES(X)                                                       \
  X template void Eigen::PartialPivLU<Eigen::MatrixXd>::compute();                             \
  X template void Eigen::PartialPivLU<Eigen::MatrixXcd>::compute();                            \
  X template void Eigen::FullPivLU<Eigen::MatrixXd>::computeInPlace();                         \
  X template void Eigen::HouseholderQR<Eigen::MatrixXd>::computeInPlace();                     \
  X template void Eigen::HouseholderQR<Eigen::MatrixXcd>::computeInPlace();                    \
  X template void Eigen::ColPivHouseholderQR<Eigen::MatrixXd>::computeInPlace();               \
  X template void Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>::computeInPlace();    \
  /* Q of a Hessenberg or QR decomposition as a matrix (matrixQ(), householderQ()): the   */   \
  /* blocked Householder products, 2-3 s of each of nine files' compile time (issue 14). */   \
  X template void Eigen::HouseholderSequence<Eigen::MatrixXd, Eigen::VectorXd, 1>::evalTo<     \
      Eigen::MatrixXd, Eigen::VectorXd>(Eigen::MatrixXd&, Eigen::VectorXd&) const;

// The declarations. The eigen_instances_*.cc files expand the same lists without `extern`: an
// explicit instantiation definition may follow its declaration in one file ([temp.explicit]).
FLAPKIT_EIGEN_REAL_EIGEN_INSTANCES(extern)
FLAPKIT_EIGEN_COMPLEX_EIGEN_INSTANCES(extern)
FLAPKIT_EIGEN_SVD_INSTANCES(extern)
FLAPKIT_EIGEN_SOLVER_INSTANCES(extern)

#endif  // FLAPKIT_PCH_EIGEN_INSTANCES_H_
