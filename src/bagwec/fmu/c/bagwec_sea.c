/* Irregular sea of the bagwec FMU (see bagwec_sea.h and bagwec/fmu/c/README.md).
 *
 * Realisation (identical to bagwec.timedomain.waves.irregular_wave), with R = repeat_factor:
 *   dw = 2 pi / (R duration),  w_k = k dw for k = ceil(w_min / dw) .. floor(w_max / dw),
 *   [w_min, w_max] = [band_lo w_p, band_hi w_p] clipped to the excitation table,
 *   a_k = sqrt(2 S_J(w_k) dw),  phi_j = 2 pi u_j (SplitMix64, j = k - k_min),
 *   eta(t) = r(t) Re sum_j a_j e^{i(w_j t + phi_j)},
 *   F_e(t) = r(t) Re sum_j a_j X_e(w_j) e^{i(w_j t + phi_j)}  (X linear in the table),
 * evaluated with their exact first and second time derivatives on the knots t_n = n D by a
 * Bluestein
 * (chirp-z) transform in blocks: with W(a) = exp(2 pi i a / M), M = 2 pi / (dw dt),
 *   sum_j c_j W((k0 + j) n) = W(k0 n) w(m) sum_j [c_j W(j n0) w(j)] conj(w(m - j)),
 * n = n0 + m, w(x) = exp(i pi x^2 / M); every phase is reduced exactly with fmod before
 * the cosine, so the grid values carry round-off only (no phase drift with time).
 */
#include "bagwec_sea.h"

#include <math.h>
#include <stddef.h>
#include <string.h>

#define BAGWEC_TWO_PI 6.283185307179586
#define BAGWEC_PI 3.141592653589793
#define MAX_COMPONENTS 4000000L

uint64_t bagwec_splitmix64(uint64_t seed, uint64_t k) {
    uint64_t z = seed + (k + 1u) * 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

double bagwec_phase(uint64_t seed, uint64_t k) {
    double u = (double)(bagwec_splitmix64(seed, k) >> 11) * 0x1.0p-53;
    return BAGWEC_TWO_PI * u;
}

double bagwec_jonswap(double omega, double hs, double tp, double gamma) {
    double wp = 2.0 * BAGWEC_PI / tp;
    double s_pm, sigma, peak;
    if (!(omega > 0.0)) return 0.0;
    s_pm = 5.0 / 16.0 * pow(hs, 2.0) * pow(wp, 4.0) * pow(omega, -5.0)
           * exp(-1.25 * pow(omega / wp, -4.0));
    sigma = omega <= wp ? 0.07 : 0.09;
    peak = pow(gamma, exp(-0.5 * pow((omega - wp) / (sigma * wp), 2.0)));
    return (1.0 - 0.287 * log(gamma)) * s_pm * peak;
}

double bagwec_interp(double x, const double *xp, const double *fp, int n, int stride) {
    int lo = 0, hi = n - 1;
    if (x <= xp[0]) return fp[0];
    if (x >= xp[n - 1]) return fp[(size_t)(n - 1) * stride];
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (xp[mid] <= x) lo = mid; else hi = mid;
    }
    {
        double f0 = fp[(size_t)lo * stride], f1 = fp[(size_t)(lo + 1) * stride];
        double slope = (f1 - f0) / (xp[lo + 1] - xp[lo]);
        return slope * (x - xp[lo]) + f0;
    }
}

/* exp(2 pi i a / period) with a reduced exactly modulo period (a an integer < 2^53) */
static void unit_phase(double a, double period, double *re, double *im) {
    double r = fmod(a, period);
    double ang = BAGWEC_TWO_PI * (r / period);
    *re = cos(ang);
    *im = sin(ang);
}

static void fft(double *re, double *im, int n, const double *tw_re, const double *tw_im,
                int inverse) {
    int i, j = 0, len;
    for (i = 1; i < n; i++) {  /* bit reversal */
        int bit = n >> 1;
        for (; j & bit; bit >>= 1) j ^= bit;
        j ^= bit;
        if (i < j) {
            double t = re[i]; re[i] = re[j]; re[j] = t;
            t = im[i]; im[i] = im[j]; im[j] = t;
        }
    }
    for (len = 2; len <= n; len <<= 1) {
        int half = len >> 1, step = n / len, k;
        for (i = 0; i < n; i += len) {
            for (k = 0; k < half; k++) {
                double wr = tw_re[k * step], wi = inverse ? -tw_im[k * step] : tw_im[k * step];
                int a = i + k, b = i + k + half;
                double xr = re[b] * wr - im[b] * wi, xi = re[b] * wi + im[b] * wr;
                re[b] = re[a] - xr; im[b] = im[a] - xi;
                re[a] += xr; im[a] += xi;
            }
        }
    }
}

int bagwec_sea_init(bagwec_sea *sea, double hs, double tp, double gamma, uint64_t seed,
                    double duration, double dt, double ramp, double repeat_factor,
                    double band_lo, double band_hi, const double *omega_db,
                    const double *x_re, const double *x_im, int n_w, int n_exc,
                    void *(*alloc)(size_t, size_t)) {
    double d_omega = BAGWEC_TWO_PI / (repeat_factor * duration);
    double wp = BAGWEC_TWO_PI / tp;
    double w_min = band_lo * wp > omega_db[0] ? band_lo * wp : omega_db[0];
    double w_max = band_hi * wp < omega_db[n_w - 1] ? band_hi * wp : omega_db[n_w - 1];
    double kmin = ceil(w_min / d_omega), kmax = floor(w_max / d_omega);
    int n_col = 1 + n_exc, j, e, len, b;
    long k_count;
    memset(sea, 0, sizeof(*sea));
    if (!(kmax >= kmin)) return -2;
    k_count = (long)(kmax - kmin) + 1;
    if (k_count > MAX_COMPONENTS) return -3;
    sea->n_exc = n_exc;
    sea->n_comp = (int)k_count;
    sea->k0 = (long)kmin;
    sea->d_omega = d_omega;
    sea->dt = dt;
    sea->m_period = BAGWEC_TWO_PI / (d_omega * dt);
    /* a whole number of knots per repeat period (to 1e-9): exactly periodic, as the FFT
     * path of bagwec.timedomain.waves.WaveComponents assumes; the phases then reduce exactly */
    if (fabs(sea->m_period - floor(sea->m_period + 0.5)) <= 1e-9 * sea->m_period)
        sea->m_period = floor(sea->m_period + 0.5);
    sea->ramp = ramp;
    sea->n0 = -1;
    len = 4096;
    while (len < 2 * sea->n_comp) len <<= 1;
    sea->fft_len = len;
    sea->block = len - sea->n_comp;
    b = sea->block;
    sea->c_re = alloc((size_t)sea->n_comp * n_col, sizeof(double));
    sea->c_im = alloc((size_t)sea->n_comp * n_col, sizeof(double));
    sea->omega = alloc((size_t)sea->n_comp, sizeof(double));
    sea->chirp_re = alloc((size_t)len, sizeof(double));
    sea->chirp_im = alloc((size_t)len, sizeof(double));
    sea->work_re = alloc((size_t)len, sizeof(double));
    sea->work_im = alloc((size_t)len, sizeof(double));
    sea->tw_re = alloc((size_t)len / 2, sizeof(double));
    sea->tw_im = alloc((size_t)len / 2, sizeof(double));
    sea->pre_re = alloc((size_t)sea->n_comp, sizeof(double));
    sea->pre_im = alloc((size_t)sea->n_comp, sizeof(double));
    sea->post_re = alloc((size_t)b + 1, sizeof(double));
    sea->post_im = alloc((size_t)b + 1, sizeof(double));
    sea->val = alloc((size_t)n_col * (b + 1), sizeof(double));
    sea->der = alloc((size_t)n_col * (b + 1), sizeof(double));
    sea->der2 = alloc((size_t)n_col * (b + 1), sizeof(double));
    if (!sea->c_re || !sea->c_im || !sea->omega || !sea->chirp_re || !sea->chirp_im
        || !sea->work_re || !sea->work_im || !sea->tw_re || !sea->tw_im || !sea->pre_re
        || !sea->pre_im || !sea->post_re || !sea->post_im || !sea->val || !sea->der
        || !sea->der2)
        return -1;
    for (j = 0; j < sea->n_comp; j++) {
        double w = (kmin + j) * d_omega;
        double amp = sqrt(2.0 * bagwec_jonswap(w, hs, tp, gamma) * d_omega);
        double phi = bagwec_phase(seed, (uint64_t)j);
        double cr = cos(phi), ci = sin(phi);
        sea->omega[j] = w;
        sea->c_re[(size_t)j * n_col] = amp * cr;
        sea->c_im[(size_t)j * n_col] = amp * ci;
        for (e = 0; e < n_exc; e++) {
            double xr = amp * bagwec_interp(w, omega_db, x_re + e, n_w, n_exc);
            double xi = amp * bagwec_interp(w, omega_db, x_im + e, n_w, n_exc);
            sea->c_re[(size_t)j * n_col + 1 + e] = xr * cr - xi * ci;
            sea->c_im[(size_t)j * n_col + 1 + e] = xr * ci + xi * cr;
        }
    }
    for (j = 0; j < len / 2; j++) {
        double ang = -BAGWEC_TWO_PI * (double)j / (double)len;
        sea->tw_re[j] = cos(ang);
        sea->tw_im[j] = sin(ang);
    }
    /* chirp filter conj(w(d)), d = -(K-1) .. B, circularly */
    for (j = 0; j < len; j++) { sea->chirp_re[j] = 0.0; sea->chirp_im[j] = 0.0; }
    for (j = 0; j <= b; j++) {
        double re, im;
        unit_phase((double)j * (double)j, 2.0 * sea->m_period, &re, &im);
        sea->chirp_re[j] = re;
        sea->chirp_im[j] = -im;
    }
    for (j = 1; j < sea->n_comp; j++) {
        sea->chirp_re[len - j] = sea->chirp_re[j];
        sea->chirp_im[len - j] = sea->chirp_im[j];
    }
    fft(sea->chirp_re, sea->chirp_im, len, sea->tw_re, sea->tw_im, 0);
    return 0;
}

void bagwec_sea_free(bagwec_sea *sea, void (*release)(void *)) {
    void *ptrs[19];
    int i;
    ptrs[0] = sea->c_re; ptrs[1] = sea->c_im; ptrs[2] = sea->omega; ptrs[3] = sea->chirp_re;
    ptrs[4] = sea->chirp_im; ptrs[5] = sea->work_re; ptrs[6] = sea->work_im;
    ptrs[7] = sea->tw_re; ptrs[8] = sea->tw_im; ptrs[9] = sea->pre_re; ptrs[10] = sea->pre_im;
    ptrs[11] = sea->post_re; ptrs[12] = sea->post_im; ptrs[13] = sea->val; ptrs[14] = sea->der;
    ptrs[15] = sea->der2; ptrs[16] = sea->g_val; ptrs[17] = sea->g_der; ptrs[18] = sea->g_der2;
    for (i = 0; i < 19; i++) if (ptrs[i]) release(ptrs[i]);
    memset(sea, 0, sizeof(*sea));
    sea->n0 = -1;
}

static void fill_block(bagwec_sea *sea, long n0) {
    int K = sea->n_comp, L = sea->fft_len, B = sea->block, n_col = 1 + sea->n_exc;
    int j, m, col, deriv;
    double inv_l = 1.0 / (double)L;
    for (j = 0; j < K; j++) {
        double ar, ai, br, bi;
        unit_phase((double)j * (double)n0, sea->m_period, &ar, &ai);
        unit_phase((double)j * (double)j, 2.0 * sea->m_period, &br, &bi);
        sea->pre_re[j] = ar * br - ai * bi;
        sea->pre_im[j] = ar * bi + ai * br;
    }
    for (m = 0; m <= B; m++) {
        double ar, ai, br, bi;
        unit_phase((double)sea->k0 * (double)(n0 + m), sea->m_period, &ar, &ai);
        unit_phase((double)m * (double)m, 2.0 * sea->m_period, &br, &bi);
        sea->post_re[m] = ar * br - ai * bi;
        sea->post_im[m] = ar * bi + ai * br;
    }
    for (col = 0; col < n_col; col++) {
        for (deriv = 0; deriv < 3; deriv++) {
            double *out = (deriv == 0 ? sea->val : deriv == 1 ? sea->der : sea->der2)
                          + (size_t)col * (B + 1);
            double *re = sea->work_re, *im = sea->work_im;
            for (j = 0; j < K; j++) {
                double cr = sea->c_re[(size_t)j * n_col + col];
                double ci = sea->c_im[(size_t)j * n_col + col];
                if (deriv == 1) {  /* i w c */
                    double w = sea->omega[j], t = cr;
                    cr = -w * ci;
                    ci = w * t;
                } else if (deriv == 2) {  /* -w^2 c */
                    double w2 = sea->omega[j] * sea->omega[j];
                    cr = -w2 * cr;
                    ci = -w2 * ci;
                }
                re[j] = cr * sea->pre_re[j] - ci * sea->pre_im[j];
                im[j] = cr * sea->pre_im[j] + ci * sea->pre_re[j];
            }
            for (j = K; j < L; j++) { re[j] = 0.0; im[j] = 0.0; }
            fft(re, im, L, sea->tw_re, sea->tw_im, 0);
            for (j = 0; j < L; j++) {
                double xr = re[j] * sea->chirp_re[j] - im[j] * sea->chirp_im[j];
                double xi = re[j] * sea->chirp_im[j] + im[j] * sea->chirp_re[j];
                re[j] = xr;
                im[j] = xi;
            }
            fft(re, im, L, sea->tw_re, sea->tw_im, 1);
            for (m = 0; m <= B; m++)
                out[m] = (re[m] * sea->post_re[m] - im[m] * sea->post_im[m]) * inv_l;
        }
    }
    /* half-cosine ramp r(t), applied as in bagwec.timedomain.integrate.irregular_input */
    if (sea->ramp > 0.0) {
        for (m = 0; m <= B; m++) {
            double t = (double)(n0 + m) * sea->dt;
            double x = t / sea->ramp, k = BAGWEC_PI / sea->ramp, r, dr, ddr;
            if (x >= 1.0) continue;
            if (x < 0.0) x = 0.0;
            r = 0.5 * (1.0 - cos(BAGWEC_PI * x));
            dr = 0.5 * k * sin(BAGWEC_PI * x);
            ddr = 0.5 * k * k * cos(BAGWEC_PI * x);
            for (col = 0; col < n_col; col++) {
                double *v = sea->val + (size_t)col * (B + 1), *d = sea->der + (size_t)col * (B + 1);
                double *e = sea->der2 + (size_t)col * (B + 1);
                e[m] = ddr * v[m] + 2.0 * dr * d[m] + r * e[m];
                d[m] = dr * v[m] + r * d[m];
                v[m] = r * v[m];
            }
        }
    }
    sea->n0 = n0;
    sea->fills++;
}

int bagwec_sea_precompute(bagwec_sea *sea, long n_first, long n_last,
                          void *(*alloc)(size_t, size_t)) {
    int n_col = 1 + sea->n_exc, B = sea->block, col;
    long len = n_last - n_first + 1, n0, m;
    if (n_first < 0 || len < 2) return 0;
    sea->g_val = alloc((size_t)n_col * (size_t)len, sizeof(double));
    sea->g_der = alloc((size_t)n_col * (size_t)len, sizeof(double));
    sea->g_der2 = alloc((size_t)n_col * (size_t)len, sizeof(double));
    if (!sea->g_val || !sea->g_der || !sea->g_der2) return -1;
    /* blocks at multiples of B: the values (round-off included) do not depend on n_first,
     * so an FMU state restored into another instance continues bit for bit */
    for (n0 = n_first / B * B; n0 <= n_last; n0 += B) {
        long lo = n0 < n_first ? n_first - n0 : 0;
        long hi = n_last - n0 < B - 1 ? n_last - n0 : B - 1;
        fill_block(sea, n0);
        for (col = 0; col < n_col; col++)
            for (m = lo; m <= hi; m++) {
                size_t src = (size_t)col * (B + 1) + (size_t)m;
                size_t dst = (size_t)col * (size_t)len + (size_t)(n0 + m - n_first);
                sea->g_val[dst] = sea->val[src];
                sea->g_der[dst] = sea->der[src];
                sea->g_der2[dst] = sea->der2[src];
            }
    }
    sea->g_n0 = n_first;
    sea->g_len = len;
    return 0;
}

/* the samples n and n + 1: arrays, row stride and index of n */
typedef struct { const double *val, *der, *der2; size_t stride, m; } sea_view;

static sea_view view_of(bagwec_sea *sea, long n) {
    sea_view v;
    if (sea->g_val && n >= sea->g_n0 && n + 1 < sea->g_n0 + sea->g_len) {
        v.val = sea->g_val; v.der = sea->g_der; v.der2 = sea->g_der2;
        v.stride = (size_t)sea->g_len;
        v.m = (size_t)(n - sea->g_n0);
        return v;
    }
    v.m = (size_t)bagwec_sea_locate(sea, n);
    v.val = sea->val; v.der = sea->der; v.der2 = sea->der2;
    v.stride = (size_t)sea->block + 1;
    return v;
}

long bagwec_sea_locate(bagwec_sea *sea, long n) {
    if (sea->n0 < 0 || n < sea->n0 || n + 1 > sea->n0 + sea->block) {
        long n0 = n - sea->block / 8;  /* a little history for solvers that step back */
        if (n0 < 0) n0 = 0;
        fill_block(sea, n0);
    }
    return n - sea->n0;
}

void bagwec_sea_input(bagwec_sea *sea, double t, double *u, double *eta) {
    int n_exc = sea->n_exc, col;
    double D = sea->dt, D2 = D * D, D3 = D2 * D, D4 = D3 * D, D5 = D4 * D;
    long n = (long)floor(t / D);
    double tau;
    sea_view v;
    if (n < 0) n = 0;
    v = view_of(sea, n);
    tau = t - (double)n * D;
    for (col = 0; col <= n_exc; col++) {
        size_t o = (size_t)col * v.stride + v.m;
        double f0 = v.val[o], f1 = v.val[o + 1], g0 = v.der[o], g1 = v.der[o + 1];
        double e0 = v.der2[o], e1 = v.der2[o + 1];
        double d0 = f1 - f0 - g0 * D - e0 * D2 / 2.0, d1 = g1 - g0 - e0 * D, d2 = e1 - e0;
        double c[6];
        c[0] = f0;
        c[1] = g0;
        c[2] = e0 / 2.0;
        c[3] = (10.0 * d0 - 4.0 * d1 * D + d2 * D2 / 2.0) / D3;
        c[4] = (-15.0 * d0 + 7.0 * d1 * D - d2 * D2) / D4;
        c[5] = (6.0 * d0 - 3.0 * d1 * D + d2 * D2 / 2.0) / D5;
        if (col == 0) {
            *eta = c[0] + tau * (c[1] + tau * (c[2] + tau * (c[3] + tau * (c[4] + tau * c[5]))));
        } else {
            int i = col - 1, j;
            for (j = 0; j < 6; j++) u[i + n_exc * j] = c[j];
        }
    }
    u[6 * n_exc] = (double)n * D;
}

size_t bagwec_sea_struct_size(void) { return sizeof(bagwec_sea); }

void bagwec_sea_knot(bagwec_sea *sea, long n, double *val, double *der, double *der2) {
    int col;
    sea_view v = view_of(sea, n);
    for (col = 0; col <= sea->n_exc; col++) {
        size_t o = (size_t)col * v.stride + v.m;
        val[col] = v.val[o];
        der[col] = v.der[o];
        der2[col] = v.der2[o];
    }
}
