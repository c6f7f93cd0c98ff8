/* afc_rt: the AFC/HRS adaptive law of [PerezArancibia2011], eqs. (12)-(18), for real-time
 * targets. Dependency-free C99 (only <math.h>), no allocation, one call per sample.
 *
 * Per sample k (the conventions of flapkit's simulator, docs/simulation.md):
 *   theta_i(k) = 2 pi fmod(i k, N) / N                 (exact for k < 2^53)
 *   alpha_i(k) = alpha_i(k-1) + gamma_i e(k-1) sin(theta_i(k) + phi_i)          eq. (17)
 *   beta_i(k)  = beta_i(k-1)  + gamma_i e(k-1) cos(theta_i(k) + phi_i)          eq. (18)
 *   u(k)       = -sum_i [alpha_i(k) sin theta_i(k) + beta_i(k) cos theta_i(k)]  eq. (16)
 *   then clipped to +-u_limit when u_limit > 0,
 * with e(k) = y(k) - y_d(k) the tracking error measured after u(k) was applied (eqs. (10)-(11))
 * and e(-1) = 0, alpha_i(-1) = beta_i(-1) = 0.
 *
 * Use:
 *   afc_rt_state s;
 *   afc_rt_init(&s);
 *   double e_prev = 0.0;
 *   each sample: u = afc_rt_update(&s, &params, e_prev); apply u; read y;
 *                e_prev = y - y_d;
 * `params` usually comes from a header written by `flapkit tune --header FILE.h`.
 */
#ifndef AFC_RT_H_
#define AFC_RT_H_

#ifdef __cplusplus
extern "C" {
#endif

#define AFC_RT_MAX_HARMONICS 32

typedef struct {
  int harmonics;               /* n, 1 .. AFC_RT_MAX_HARMONICS */
  double samples_per_cycle;    /* N = f_s / f_r, real, > 2 */
  double u_limit;              /* |u| <= u_limit; 0 or negative: no limit */
  int index[AFC_RT_MAX_HARMONICS];    /* harmonic numbers i (1 = fundamental) */
  double gamma[AFC_RT_MAX_HARMONICS]; /* adaptation gains gamma_i */
  double cos_phi[AFC_RT_MAX_HARMONICS]; /* cos(phi_i), precomputed */
  double sin_phi[AFC_RT_MAX_HARMONICS]; /* sin(phi_i), precomputed */
} afc_rt_params;

typedef struct {
  double alpha[AFC_RT_MAX_HARMONICS];
  double beta[AFC_RT_MAX_HARMONICS];
  double k;            /* sample number of the next update (a double: exact up to 2^53) */
  long saturated;      /* samples on which u was clipped */
} afc_rt_state;

/* Zero state: k = 0, alpha = beta = 0. */
void afc_rt_init(afc_rt_state* state);

/* One sample: updates alpha_i, beta_i from e_prev = e(k-1) and returns u(k) (clipped). */
double afc_rt_update(afc_rt_state* state, const afc_rt_params* params, double e_prev);

/* Fills cos_phi and sin_phi from phi (radians) for harmonics 0 .. params->harmonics - 1. */
void afc_rt_set_phases(afc_rt_params* params, const double* phi);

#ifdef __cplusplus
}
#endif

#endif /* AFC_RT_H_ */
