// A downstream program of the installed flapkit libraries (tests/install/downstream_test.sh):
// identifies a model from a CSV record, tunes a one-harmonic AFC controller for it and prints
// the loop's margins.
//   downstream DATA.csv ORDER SAMPLES_PER_CYCLE MODEL_OUT.json AFC_OUT.json
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "afc/config.h"
#include "afc/tune.h"
#include "flapkit/version.h"
#include "sysid/csv.h"
#include "sysid/state_space.h"
#include "sysid/subspace.h"

int main(int argc, char** argv) {
  if (argc != 6) {
    std::fprintf(stderr, "usage: downstream DATA.csv ORDER SAMPLES_PER_CYCLE MODEL.json AFC.json\n");
    return 2;
  }
  // The headers and the library must be of the same version.
  if (std::string(flapkit::LibraryVersion()) != flapkit::kVersion) {
    std::fprintf(stderr, "headers %s, library %s\n", flapkit::kVersion, flapkit::LibraryVersion());
    return 1;
  }
  try {
    const sysid::IoRecord record = sysid::ReadIoCsv(argv[1]);
    sysid::SubspaceOptions options;
    options.order = std::atoi(argv[2]);
    const sysid::IdentifyResult id =
        sysid::IdentifySubspace(record.u, record.y, record.sample_rate_hz, options);
    if (id.status != sysid::IdentifyStatus::kSuccess) {
      std::fprintf(stderr, "identify: %s\n", id.message.c_str());
      return 1;
    }
    sysid::WriteStateSpace(id.model, argv[4]);

    afc::TuneOptions tune;
    tune.sample_rate_hz = id.model.sample_rate_hz;
    tune.samples_per_cycle = std::atof(argv[3]);
    tune.harmonics = {1};
    const afc::TuneResult tuned = afc::Tune({id.model}, tune);
    if (!tuned.feasible) {
      std::fprintf(stderr, "tune: no feasible design\n");
      return 1;
    }
    afc::WriteAfcConfig(tuned.config, argv[5]);
    const sysid::Margins& m = tuned.analyses.front().margins;
    std::printf("flapkit %s: order %d from %ld samples at %.10g Hz\n", flapkit::LibraryVersion(),
                id.model.order(), record.size(), record.sample_rate_hz);
    std::printf("gain_margin_db %.12g\nphase_margin_deg %.12g\nmodulus_margin %.12g\n",
                m.gain_margin_db.value_or(-1), m.phase_margin_deg.value_or(-1), m.modulus_margin);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  return 0;
}
