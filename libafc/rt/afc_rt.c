/* afc_rt: see afc_rt.h. C99, no allocation, no globals. */
#include "afc_rt.h"

#include <math.h>

static const double kTwoPi = 6.283185307179586476925286766559;

void afc_rt_init(afc_rt_state* state) {
  int i;
  for (i = 0; i < AFC_RT_MAX_HARMONICS; ++i) {
    state->alpha[i] = 0.0;
    state->beta[i] = 0.0;
  }
  state->k = 0.0;
  state->saturated = 0;
}

void afc_rt_set_phases(afc_rt_params* params, const double* phi) {
  int h;
  for (h = 0; h < params->harmonics && h < AFC_RT_MAX_HARMONICS; ++h) {
    params->cos_phi[h] = cos(phi[h]);
    params->sin_phi[h] = sin(phi[h]);
  }
}

double afc_rt_update(afc_rt_state* state, const afc_rt_params* params, double e_prev) {
  const double n = params->samples_per_cycle;
  double u = 0.0;
  int h;
  for (h = 0; h < params->harmonics && h < AFC_RT_MAX_HARMONICS; ++h) {
    /* i k is exact in double; reducing it modulo N before scaling keeps the argument of sin and
     * cos below 2 pi, so the phase does not lose digits as k grows. */
    const double theta = kTwoPi * (fmod((double)params->index[h] * state->k, n) / n);
    const double s = sin(theta), c = cos(theta);
    /* sin(theta + phi) and cos(theta + phi) by the addition formulas. */
    const double sp = s * params->cos_phi[h] + c * params->sin_phi[h];
    const double cp = c * params->cos_phi[h] - s * params->sin_phi[h];
    const double g = params->gamma[h] * e_prev;
    state->alpha[h] += g * sp;
    state->beta[h] += g * cp;
    u -= state->alpha[h] * s + state->beta[h] * c;
  }
  if (params->u_limit > 0.0) {
    if (u > params->u_limit) {
      u = params->u_limit;
      ++state->saturated;
    } else if (u < -params->u_limit) {
      u = -params->u_limit;
      ++state->saturated;
    }
  }
  state->k += 1.0;
  return u;
}
