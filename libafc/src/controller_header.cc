#include "afc/controller_header.h"

#include <cctype>
#include <cmath>
#include <stdexcept>

#include "internal/number_format.h"

namespace afc {
namespace {

std::string Exact(double v) {
  std::string s = sysid::internal::FormatG(v, 17);
  // A C floating constant needs a '.' or an exponent.
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";
  return s;
}

std::string List(const std::vector<double>& v) {
  std::string s = "{";
  for (size_t k = 0; k < v.size(); ++k) s += (k ? ", " : "") + Exact(v[k]);
  return s + "}";
}

}  // namespace

bool IsCIdentifier(const std::string& s) {
  bool ident = !s.empty() && !std::isdigit(static_cast<unsigned char>(s[0]));
  for (char ch : s) ident = ident && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_');
  return ident;
}

std::string ControllerHeader(const AfcConfig& c, const std::string& prefix,
                             const std::string& comment) {
  if (!IsCIdentifier(prefix)) throw std::invalid_argument("\"" + prefix + "\" is not a C identifier");
  if (c.harmonics.size() > 32) {
    throw std::invalid_argument("afc_rt takes at most 32 harmonics (AFC_RT_MAX_HARMONICS)");
  }
  std::string upper;
  for (char ch : prefix) upper += static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  const int n = static_cast<int>(c.harmonics.size());
  std::vector<double> gamma, phi, cphi, sphi, cw, sw;
  std::string index = "{";
  for (int h = 0; h < n; ++h) {
    const Harmonic& hm = c.harmonics[static_cast<size_t>(h)];
    index += (h ? ", " : "") + std::to_string(hm.index);
    gamma.push_back(hm.gamma);
    phi.push_back(hm.phi_rad);
    cphi.push_back(std::cos(hm.phi_rad));
    sphi.push_back(std::sin(hm.phi_rad));
    cw.push_back(std::cos(c.Omega(hm.index)));
    sw.push_back(std::sin(c.Omega(hm.index)));
  }
  index += "}";
  const std::string guard = upper + "_H_";
  std::string s;
  s += "/* " + comment + "\n";
  s += " * Parameters of the AFC/HRS law, eqs. (12)-(18) of [PerezArancibia2011], for afc_rt.h\n";
  s += " * (libafc/rt in flapkit). Generated: edit the flapkit.afc/1 file and regenerate. */\n";
  s += "#ifndef " + guard + "\n#define " + guard + "\n\n#include \"afc_rt.h\"\n\n";
  s += "#define " + upper + "_SAMPLE_RATE_HZ " + Exact(c.sample_rate_hz) + "\n";
  s += "#define " + upper + "_REFERENCE_HZ " + Exact(c.reference_hz()) + "\n";
  s += "#define " + upper + "_SAMPLES_PER_CYCLE " + Exact(c.samples_per_cycle) + "\n";
  s += "#define " + upper + "_HARMONICS " + std::to_string(n) + "\n";
  s += "#define " + upper + "_U_LIMIT " + Exact(c.u_limit.value_or(0.0)) +
       (c.u_limit ? "\n" : " /* no limit */\n");
  s += "\n/* The law's parameters: harmonics, N, u_limit (0: none), index i, gamma_i,\n"
       " * cos(phi_i), sin(phi_i). */\n";
  s += "static const afc_rt_params " + prefix + "_params = {\n";
  s += "    " + std::to_string(n) + ", " + Exact(c.samples_per_cycle) + ", " +
       Exact(c.u_limit.value_or(0.0)) + ",\n";
  s += "    " + index + ",\n    " + List(gamma) + ",\n    " + List(cphi) + ",\n    " +
       List(sphi) + "};\n\n";
  s += "/* Initializers (macros, so that a file that does not use them gets no warning):\n"
       " * phi_i in radians. */\n";
  s += "#define " + upper + "_PHI_RAD " + List(phi) + "\n";
  s += "/* Oscillator coefficients: one sample of harmonic i turns its phase by w_i = 2 pi i / N;\n"
       " * a target that runs the rotation recurrence [c, s] <- [c cos w_i - s sin w_i,\n"
       " * s cos w_i + c sin w_i] uses these (re-anchor it now and then; afc_rt.c does not need\n"
       " * them). */\n";
  s += "#define " + upper + "_COS_W " + List(cw) + "\n";
  s += "#define " + upper + "_SIN_W " + List(sw) + "\n";
  s += "\n#endif /* " + guard + " */\n";
  return s;
}

}  // namespace afc
