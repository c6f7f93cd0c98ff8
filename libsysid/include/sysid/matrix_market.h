// Matrix Market files (the SuiteSparse Matrix Collection's exchange format, R. F. Boisvert,
// R. Pozo, K. Remington, "The Matrix Market Exchange Formats: Initial Design", NIST IR 5935,
// 1996): the reader and writer of the sparse descriptor models' matrices (sysid/sparse_model.h).
// The reader is kept apart from the sparse numerics so that the fuzz targets (tests/fuzz/)
// compile only it.
#ifndef SYSID_MATRIX_MARKET_H_
#define SYSID_MATRIX_MARKET_H_

#include <Eigen/SparseCore>
#include <string>
#include <string_view>
#include <utility>

namespace sysid {

using SparseMatrixD = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;

/// Reads one Matrix Market file: "%%MatrixMarket matrix coordinate|array real|integer|pattern
/// general|symmetric|skew-symmetric". Throws InputError naming the file, line and column and
/// what to do, for a missing file, a bad banner, bad size line, a bad or non-finite entry, an
/// index out of range, or the wrong number of entries.
SparseMatrixD ReadMatrixMarket(const std::string& path);

/// ReadMatrixMarket on text in memory; `source` names it in errors (the fuzz targets').
SparseMatrixD ParseMatrixMarket(std::string_view text, const std::string& source);

/// Largest number of rows or columns ReadMatrixMarket accepts (docs/reliability.md): 2,000,000
/// (ten times docs/sparse.md's 200,000-state target), or FLAPKIT_MAX_SPARSE_STATES when set. A
/// size line above it is an InputError before anything is allocated.
long MaxSparseDimension();

/// The (rows, columns) a Matrix Market file's size line declares, checked like ReadMatrixMarket
/// checks them (the limit, and that the rest of the file can hold the declared entries), without
/// reading the entries.
std::pair<long, long> ReadMatrixMarketSize(const std::string& path);

/// Writes a sparse matrix in coordinate real general form with %.17g (round trip).
void WriteMatrixMarket(const SparseMatrixD& m, const std::string& path);

}  // namespace sysid

#endif  // SYSID_MATRIX_MARKET_H_
