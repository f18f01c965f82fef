/* Irregular sea of the bagwec FMU: SplitMix64 phases, JONSWAP amplitudes, excitation grid.
 *
 * The same realisation as bagwec.timedomain.waves.jonswap_wave /
 * bagwec.timedomain.rng.random_phases (Python) for the same parameters and seed; see
 * bagwec/fmu/c/README.md and bagwec.fmu.export.fmu_sea.
 */
#ifndef BAGWEC_SEA_H
#define BAGWEC_SEA_H

#include <stddef.h>
#include <stdint.h>

/* k-th output of SplitMix64 started from state `seed` (k = 0, 1, ...). */
uint64_t bagwec_splitmix64(uint64_t seed, uint64_t k);
/* Phase of component k in [0, 2 pi): 6.283185307179586 * ((z_k >> 11) * 2^-53). */
double bagwec_phase(uint64_t seed, uint64_t k);
/* JONSWAP density S(w) [m^2 s/rad] (DNV-RP-C205 3.5.5.4, as
 * bagwec.timedomain.waves.jonswap_spectrum). */
double bagwec_jonswap(double omega, double hs, double tp, double gamma);
/* np.interp of one table column (xp increasing, x inside the table). */
double bagwec_interp(double x, const double *xp, const double *fp, int n, int stride);

typedef struct {
    int n_exc;           /* excitation components (columns of the table) */
    int n_comp;          /* wave components K */
    long k0;             /* integer index of the first component: w_k = (k0 + j) dw */
    double d_omega;      /* [rad/s] */
    double dt;           /* knot spacing D of the grid [s] */
    double m_period;     /* repeat period / dt, M (real) */
    double ramp;         /* half-cosine ramp duration [s] */
    int fft_len;         /* L (power of two) */
    int block;           /* samples per block B (intervals; B + 1 samples stored) */
    long n0;             /* first sample of the block held (-1: none) */
    /* per component j: coefficient of eta and of each excitation column (complex) */
    double *c_re, *c_im; /* (n_comp, 1 + n_exc) */
    double *omega;       /* (n_comp) */
    /* Bluestein work */
    double *chirp_re, *chirp_im;  /* FFT of the chirp filter, (L) */
    double *work_re, *work_im;    /* (L) */
    double *tw_re, *tw_im;        /* twiddles (L / 2) */
    double *pre_re, *pre_im;      /* per block: W^{j n0} w(j), (n_comp) */
    double *post_re, *post_im;    /* per block: W^{k0 (n0+m)} w(m), (B + 1) */
    /* the block: sample m = n - n0, m = 0..B */
    /* column 0 the elevation, columns 1..n_exc the excitation, ramp applied */
    double *val;         /* (1 + n_exc, B + 1) values */
    double *der;         /* (1 + n_exc, B + 1) exact first time derivatives */
    double *der2;        /* (1 + n_exc, B + 1) exact second time derivatives */
    /* the precomputed grid (bagwec_sea_precompute): samples g_n0 .. g_n0 + g_len - 1,
     * (1 + n_exc, g_len) each; NULL: none */
    double *g_val, *g_der, *g_der2;
    long g_n0, g_len;
    long fills;          /* blocks computed so far (for tests and benchmarks) */
} bagwec_sea;

/* Build the sea; returns 0 or a negative code (allocation -1, empty band -2, too many
 * components -3). omega_db (n_w), x_re/x_im (n_w, n_exc) row-major. alloc/free: callbacks.
 * repeat_factor and band_lo/band_hi (the band in multiples of w_p, clipped to omega_db) are
 * bagwec.timedomain.waves.REPEAT_FACTOR and JONSWAP_BAND, passed in from the generated
 * bagwec_parameters.h, so the Python and the C realisation share one definition. */
int bagwec_sea_init(bagwec_sea *sea, double hs, double tp, double gamma, uint64_t seed,
                    double duration, double dt, double ramp, double repeat_factor,
                    double band_lo, double band_hi, const double *omega_db,
                    const double *x_re, const double *x_im, int n_w, int n_exc,
                    void *(*alloc)(size_t, size_t));
void bagwec_sea_free(bagwec_sea *sea, void (*release)(void *));
/* Precompute the knots n_first .. n_last (0 <= n_first <= n_last) into one table, block by
 * block: afterwards bagwec_sea_input and bagwec_sea_knot do no transform inside that range
 * (outside it they fill blocks on demand, as without). 0, or -1 out of memory. */
int bagwec_sea_precompute(bagwec_sea *sea, long n_first, long n_last,
                          void *(*alloc)(size_t, size_t));
/* Make the block hold samples n and n + 1 (n >= 0); returns the index m = n - n0. */
long bagwec_sea_locate(bagwec_sea *sea, long n);
/* Quintic Hermite coefficients (value, first and second derivative at both knots) of the
 * knot interval holding t >= 0, as bagwec.timedomain.integrate.irregular_input:
 * u[i + n_exc c] the c-th coefficient of component i (c = 0..5), u[6 n_exc] = t_n; eta at t
 * (same quintic). */
void bagwec_sea_input(bagwec_sea *sea, double t, double *u, double *eta);
/* Size of bagwec_sea and the grid values at knot n (1 + n_exc each: eta, then the
 * excitation; ramp applied): for tests through ctypes. */
size_t bagwec_sea_struct_size(void);
void bagwec_sea_knot(bagwec_sea *sea, long n, double *val, double *der, double *der2);

#endif
