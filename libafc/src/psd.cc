// WelchPsd and PsdCsv (afc/psd.h, which gives the definition and its Parseval identity).
#include "afc/psd.h"

#include <fftw3.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "internal/number_format.h"

namespace afc {
namespace {

// FFTW's planner is not thread-safe (only fftw_execute is): plans are made and destroyed under
// this lock.
std::mutex& PlannerMutex() {
  static std::mutex m;
  return m;
}

struct FftwFree {
  void operator()(void* p) const { fftw_free(p); }
};
struct PlanDestroy {
  void operator()(fftw_plan_s* p) const {
    std::lock_guard<std::mutex> lock(PlannerMutex());
    fftw_destroy_plan(p);
  }
};

}  // namespace

Psd WelchPsd(const Eigen::VectorXd& x, double sample_rate_hz, int segment, double overlap) {
  if (!(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0)) {
    throw std::invalid_argument("WelchPsd: sample_rate_hz is " + std::to_string(sample_rate_hz) +
                                ", must be finite and positive");
  }
  if (segment < 2) {
    throw std::invalid_argument("WelchPsd: segment is " + std::to_string(segment) +
                                " samples, must be at least 2");
  }
  if (!(overlap >= 0.0 && overlap < 1.0)) {
    throw std::invalid_argument("WelchPsd: overlap is " + std::to_string(overlap) +
                                ", must be in [0, 1) (a fraction of the segment; 0.5 is usual)");
  }
  if (x.size() < segment) {
    throw std::invalid_argument("WelchPsd: the signal has " + std::to_string(x.size()) +
                                " samples, fewer than one segment of " + std::to_string(segment) +
                                " (use a shorter segment or a longer run)");
  }
  if (!x.allFinite()) {
    throw std::invalid_argument("WelchPsd: the signal has non-finite samples");
  }

  const long L = segment;
  const long hop = L - static_cast<long>(std::floor(overlap * static_cast<double>(L)));
  const long segments = 1 + (static_cast<long>(x.size()) - L) / hop;
  const long bins = L / 2 + 1;

  std::vector<double> w(static_cast<size_t>(L));
  double w2 = 0.0;
  for (long j = 0; j < L; ++j) {
    w[j] = 0.5 - 0.5 * std::cos(2.0 * M_PI * static_cast<double>(j) / static_cast<double>(L));
    w2 += w[j] * w[j];
  }

  std::unique_ptr<double, FftwFree> in(fftw_alloc_real(static_cast<size_t>(L)));
  std::unique_ptr<fftw_complex, FftwFree> out(fftw_alloc_complex(static_cast<size_t>(bins)));
  if (!in || !out) throw std::bad_alloc();
  std::unique_ptr<fftw_plan_s, PlanDestroy> plan;
  {
    // FFTW_ESTIMATE: no timing measurements, so the plan (and the result) is the same run to run.
    std::lock_guard<std::mutex> lock(PlannerMutex());
    plan.reset(fftw_plan_dft_r2c_1d(static_cast<int>(L), in.get(), out.get(), FFTW_ESTIMATE));
  }
  if (!plan) throw std::runtime_error("WelchPsd: FFTW could not plan a transform of this size");

  std::vector<double> acc(static_cast<size_t>(bins), 0.0);
  double* const buf = in.get();
  const fftw_complex* const spec = out.get();
  for (long s = 0; s < segments; ++s) {
    const auto seg = x.segment(s * hop, L);
    const double mean = seg.mean();
    for (long j = 0; j < L; ++j) buf[j] = (seg(j) - mean) * w[j];
    fftw_execute(plan.get());
    for (long m = 0; m < bins; ++m) acc[m] += spec[m][0] * spec[m][0] + spec[m][1] * spec[m][1];
  }

  Psd psd;
  psd.hz.resize(static_cast<size_t>(bins));
  psd.density.resize(static_cast<size_t>(bins));
  const double scale = 1.0 / (sample_rate_hz * w2 * static_cast<double>(segments));
  for (long m = 0; m < bins; ++m) {
    const bool single = m == 0 || (L % 2 == 0 && m == L / 2);
    psd.hz[m] = static_cast<double>(m) * sample_rate_hz / static_cast<double>(L);
    psd.density[m] = (single ? 1.0 : 2.0) * acc[m] * scale;
  }
  return psd;
}

std::string PsdCsv(const Psd& psd) {
  if (psd.hz.size() != psd.density.size()) {
    throw std::invalid_argument("PsdCsv: hz and density have different lengths");
  }
  std::string s = "hz,density\n";
  for (size_t j = 0; j < psd.hz.size(); ++j) {
    sysid::internal::AppendShortest(s, psd.hz[j]);
    s.push_back(',');
    sysid::internal::AppendShortest(s, psd.density[j]);
    s.push_back('\n');
  }
  return s;
}

}  // namespace afc
