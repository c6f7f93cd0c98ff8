// Which subspace weighting and horizon should be flapkit's default at order 48?
//
// For several synthetic records in the spirit of data/ident.csv (the truth plant
// data/truth_plant.json driven by clipped white noise of std 0.3, plus output noise at 30 dB SNR:
// white noise through a 2nd-order Butterworth low-pass at 170 Hz plus a white floor at -40 dB,
// as in scripts/gen_sample_data.py, but with other seeds), identify order 48 with every weighting
// and a range of horizons, and report the worst relative frequency-response error from 10 Hz to
// 2 kHz (the accuracy measure), how many poles had to be reflected, and the time.
// Run: build/bin/identify_study [records]   (bench/run.sh runs it)
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "bench_paths.h"
#include "sysid/csv.h"
#include "sysid/state_space.h"
#include "sysid/subspace.h"
#include "util/plants.h"

using namespace sysid;

namespace {

// 2nd-order Butterworth low-pass by the bilinear transform with prewarping.
Eigen::VectorXd LowPass(const Eigen::VectorXd& x, double fc, double fs) {
  const double k = std::tan(M_PI * fc / fs), q = std::sqrt(2.0);
  const double norm = 1.0 / (1.0 + q * k + k * k);
  const double b0 = k * k * norm, b1 = 2 * b0, b2 = b0;
  const double a1 = 2 * (k * k - 1) * norm, a2 = (1 - q * k + k * k) * norm;
  Eigen::VectorXd y = x;
  flapkit_test::BiquadInPlace(y, b0, b1, b2, a1, a2);
  return y;
}

double WorstError(const StateSpace& model, const StateSpace& truth) {
  double worst = 0;
  for (int k = 0; k < 1000; ++k) {
    const double f = 10.0 * std::pow(200.0, k / 999.0);
    const auto g = truth.Evaluate(f);
    worst = std::max(worst, std::abs(model.Evaluate(f) - g) / std::abs(g));
  }
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  const int records = argc > 1 ? std::atoi(argv[1]) : 8;
  const StateSpace truth = ReadStateSpace(flapkit_bench::SourcePath("data/truth_plant.json"));
  const long N = 200000;
  const std::vector<int> horizons = {52, 60, 72, 96};
  const std::vector<SubspaceWeighting> weightings = {
      SubspaceWeighting::kN4sid, SubspaceWeighting::kMoesp, SubspaceWeighting::kCva};
  // err[w][h][record], refl[w][h][record], secs[w][h][record]
  std::vector<std::vector<std::vector<double>>> err(3, std::vector<std::vector<double>>(4)),
      refl = err, secs = err;
  std::vector<std::vector<double>> shipped_err(3, std::vector<double>(4));
  // Record 0 is the shipped data/ident.csv; the others are made here with other seeds.
  const IoRecord shipped = ReadIoCsv(flapkit_bench::SourcePath("data/ident.csv"));
  for (int rec = 0; rec < records; ++rec) {
    std::mt19937_64 gen(1000 + rec);
    std::normal_distribution<double> nd(0.0, 1.0);
    Eigen::VectorXd u(N), e1(N), e2(N);
    for (long k = 0; k < N; ++k) u(k) = std::clamp(0.3 * nd(gen), -1.0, 1.0);
    for (long k = 0; k < N; ++k) e1(k) = nd(gen);
    for (long k = 0; k < N; ++k) e2(k) = nd(gen);
    const Eigen::VectorXd clean = Simulate(truth, u);
    Eigen::VectorXd v = LowPass(e1, 170.0, 10000.0);
    v += 0.01 * e2;
    v *= std::sqrt(clean.squaredNorm() / v.squaredNorm() / 1000.0);  // 30 dB
    const Eigen::VectorXd y = rec == 0 ? shipped.y : Eigen::VectorXd(clean + v);
    if (rec == 0) u = shipped.u;
    for (size_t w = 0; w < weightings.size(); ++w) {
      for (size_t h = 0; h < horizons.size(); ++h) {
        SubspaceOptions opt;
        opt.order = 48;
        opt.horizon = horizons[h];
        opt.weighting = weightings[w];
        const auto t0 = std::chrono::steady_clock::now();
        const IdentifyResult r = IdentifySubspace(u, y, 10000.0, opt);
        secs[w][h].push_back(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        err[w][h].push_back(WorstError(r.model, truth));
        if (rec == 0) shipped_err[w][h] = WorstError(r.model, truth);
        refl[w][h].push_back(r.reflected_poles);
      }
    }
    std::fprintf(stderr, "record %d done\n", rec + 1);
  }
  std::printf(
      "order 48, %d records of %ld samples, worst |G - G_true| / |G_true| on 10 Hz - 2 kHz\n",
      records, N);
  std::printf("(record 1 is data/ident.csv; the others are generated with seeds 1001..)\n");
  std::printf("%-6s %7s %12s %12s %12s %12s %12s\n", "method", "horizon", "ident.csv %",
              "median err %", "max err %", "reflected", "median s");
  for (size_t w = 0; w < weightings.size(); ++w) {
    for (size_t h = 0; h < horizons.size(); ++h) {
      auto e = err[w][h], s = secs[w][h];
      std::sort(e.begin(), e.end());
      std::sort(s.begin(), s.end());
      double rsum = 0;
      for (double x : refl[w][h]) rsum += x;
      std::printf("%-6s %7d %12.3f %12.3f %12.3f %12.1f %12.3f\n", ToString(weightings[w]),
                  horizons[h], 100 * shipped_err[w][h], 100 * e[e.size() / 2], 100 * e.back(),
                  rsum / records, s[s.size() / 2]);
    }
  }
  return 0;
}
