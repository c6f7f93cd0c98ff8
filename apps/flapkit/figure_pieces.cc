// flapkit/figure_pieces.h: the pieces of every command's figures (ranges, decimation, grids,
// labels).
#include "flapkit/figure_pieces.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "sysid/frequency_response.h"

namespace flapkit {

std::pair<double, double> FiniteYRange(const plot::Panel& p) {
  double lo = INFINITY, hi = -INFINITY;
  for (const plot::Series& s : p.series) {
    for (double v : s.y) {
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
    }
  }
  return {lo, hi};
}

plot::Series EnvelopeSeries(const std::string& label, const Eigen::VectorXd& t,
                            const Eigen::VectorXd& y, int color, plot::Style style, double scale) {
  plot::Series s;
  s.label = label;
  s.color = color;
  s.style = style;
  const long n = std::min(t.size(), y.size());
  auto keep = [&](long k) {
    s.x.push_back(t(k));
    s.y.push_back(scale * y(k));
  };
  if (n <= 4 * kPlotBuckets) {
    for (long k = 0; k < n; ++k) keep(k);
    return s;
  }
  for (long b = 0; b < kPlotBuckets; ++b) {
    KeepEnvelope(y, b * n / kPlotBuckets, (b + 1) * n / kPlotBuckets, keep);
  }
  return s;
}

void LeaveRoomAtTop(plot::Panel* p, double top) {
  auto [lo, hi] = FiniteYRange(*p);
  for (const plot::RefLine& l : p->hlines) {
    lo = std::min(lo, l.value);
    hi = std::max(hi, l.value);
  }
  if (!(lo < hi)) return;  // flat or empty: plot.cc pads it
  const double span = hi - lo;
  p->y_min = lo - 0.04 * span;
  p->y_max = hi + span * top / (1.0 - top);
}

std::vector<double> HarmonicGrid(const afc::AfcConfig& c, double lo, int points) {
  const double fs = c.sample_rate_hz;
  std::vector<double> hz = sysid::LogGrid(lo, fs / 2, points);
  for (const afc::Harmonic& h : c.harmonics) {
    const double f = h.index * c.reference_hz();
    for (int k = -500; k <= 500; ++k) {
      const double x = f + 0.01 * k + (k == 0 ? 1e-6 : 0.0);
      if (x > 0 && x < fs / 2) hz.push_back(x);
    }
  }
  std::sort(hz.begin(), hz.end());
  hz.erase(std::unique(hz.begin(), hz.end()), hz.end());
  std::vector<double> out;
  for (double x : hz) {
    bool at_pole = false;
    for (const afc::Harmonic& h : c.harmonics) {
      at_pole = at_pole || std::abs(x - h.index * c.reference_hz()) < 1e-9 * fs;
    }
    if (!at_pole) out.push_back(x);
  }
  return out;
}

std::string ModelLabel(const std::string& path, int order) {
  return std::filesystem::path(path).filename().string() + " (" + std::to_string(order) +
         " states)";
}

}  // namespace flapkit
