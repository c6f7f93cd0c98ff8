// ReadIoCsv on a 200,000-row "t,u,y" record (~10 significant digits a value, about 7 MB): the
// whole read, file to vectors. Target: well under 30 ms.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "sysid/csv.h"

namespace {

constexpr long kRows = 200000;
constexpr double kFsHz = 10000.0;

// The record, written once to the temporary folder and removed at exit.
class RecordFile {
 public:
  RecordFile() {
    path_ = (std::filesystem::temp_directory_path() /
             ("csv_bench_" + std::to_string(::getpid()) + ".csv"))
                .string();
    std::mt19937_64 rng(12345);
    std::normal_distribution<double> noise(0.0, 1.0);
    std::string text = "t,u,y\n";
    text.reserve(static_cast<std::size_t>(kRows) * 40);
    char line[128];
    for (long k = 0; k < kRows; ++k) {
      const int n = std::snprintf(line, sizeof(line), "%.10g,%.10g,%.10g\n",
                                  static_cast<double>(k) / kFsHz, noise(rng), 0.01 * noise(rng));
      text.append(line, static_cast<std::size_t>(n));
    }
    bytes_ = static_cast<long>(text.size());
    std::ofstream(path_, std::ios::binary) << text;
  }
  ~RecordFile() { std::remove(path_.c_str()); }
  RecordFile(const RecordFile&) = delete;
  RecordFile& operator=(const RecordFile&) = delete;

  const std::string& path() const { return path_; }
  long bytes() const { return bytes_; }

 private:
  std::string path_;
  long bytes_ = 0;
};

const RecordFile& Record() {
  static const RecordFile file;
  return file;
}

void BM_ReadIoCsv(benchmark::State& state) {
  const RecordFile& file = Record();
  for (auto _ : state) {
    const sysid::IoRecord r = sysid::ReadIoCsv(file.path());
    if (r.size() != kRows) {
      state.SkipWithError("wrong row count");
      break;
    }
    benchmark::DoNotOptimize(r.u.data());
    benchmark::DoNotOptimize(r.y.data());
  }
  state.SetItemsProcessed(state.iterations() * kRows);
  state.SetBytesProcessed(state.iterations() * file.bytes());
}
BENCHMARK(BM_ReadIoCsv)->Unit(benchmark::kMillisecond);

// The same record already in memory: the parser alone, without the file read.
void BM_ParseIoCsv(benchmark::State& state) {
  const RecordFile& file = Record();
  std::ifstream in(file.path(), std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  for (auto _ : state) {
    const sysid::IoRecord r = sysid::ParseIoCsv(text, file.path());
    benchmark::DoNotOptimize(r.u.data());
  }
  state.SetItemsProcessed(state.iterations() * kRows);
  state.SetBytesProcessed(state.iterations() * file.bytes());
}
BENCHMARK(BM_ParseIoCsv)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
