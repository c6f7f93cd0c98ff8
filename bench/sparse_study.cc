// Driver for bench/run.sh: reads a sparse beam (scripts/gen_beam.py) and reduces it, printing
// the time of each phase, so that /usr/bin/time can report the peak memory of one reduction.
// Usage: sparse_study PREFIX [ORDER] [FS] [check]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "sysid/sparse_model.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: sparse_study PREFIX [ORDER] [FS]\n");
    return 2;
  }
  const std::string prefix = argv[1];
  const int order = argc > 2 ? std::atoi(argv[2]) : 20;
  const double fs = argc > 3 ? std::atof(argv[3]) : 10000.0;
  try {
    auto t0 = std::chrono::steady_clock::now();
    const sysid::SparseDescriptor sys = sysid::ReadSparseDescriptor(prefix, fs);
    auto t1 = std::chrono::steady_clock::now();
    sysid::SparseReduceOptions o;
    o.order = order;
    const sysid::SparseReduceResult r = sysid::ReduceSparse(sys, o);
    auto t2 = std::chrono::steady_clock::now();
    std::printf(
        "%d states -> %d: read %.2f s, reduce %.2f s (%s), ADI steps %d + %d, ranks %d + %d, "
        "shifts %zu, factorizations %d (%.0f MB kept at most), refinement steps %d, residuals %.2g "
        "%.2g, bound %.3g, sigma_1 %.4g\n",
        sys.order(), order, std::chrono::duration<double>(t1 - t0).count(),
        std::chrono::duration<double>(t2 - t1).count(), r.converged ? "converged" : "NOT converged",
        r.adi.iterations_controllability, r.adi.iterations_observability,
        r.adi.rank_controllability, r.adi.rank_observability, r.adi.shifts.size(),
        r.adi.factorizations, r.adi.factorization_bytes / 1e6, r.adi.refinement_steps,
        r.adi.residual_controllability, r.adi.residual_observability, r.error_bound,
        r.hankel_singular_values.size() ? r.hankel_singular_values(0) : 0.0);
    if (!r.converged) std::printf("%s\n", r.message.c_str());
    // The comparison with the full model's response is opt-in (a 4th argument "check"): one
    // evaluation at 0 Hz of the 20,000-state strip model took ~10 minutes and 1.2 GB (KLU's
    // fill at z = 1, where the pencil's identity block cancels; docs/sparse.md).
    if (r.converged && argc > 4 && std::string(argv[4]) == "check") {
      const sysid::SparseFrequencyEvaluator ev(sys);
      for (double hz : {0.0, 10.0, 120.0, 1000.0}) {
        std::printf("  %6.0f Hz: full %.6g%+.6gj, reduced %.6g%+.6gj\n", hz, ev.AtHz(hz).real(),
                    ev.AtHz(hz).imag(), r.model.Evaluate(hz).real(), r.model.Evaluate(hz).imag());
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sparse_study: %s\n", e.what());
    return 1;
  }
  return 0;
}
