/* Matrix functions of the exponential step of the bagwec FMU (see bagwec_solver.h). */
#include "bagwec_solver.h"

#include <float.h>
#include <math.h>
#include <string.h>

#define TAYLOR_DEGREE 14

/* c = a b (row-major n x n; c distinct from a and b) */
static void matmul(const double *a, const double *b, double *c, int n) {
    int i, j, k;
    memset(c, 0, sizeof(double) * (size_t)n * (size_t)n);
    for (i = 0; i < n; i++) {
        double *ci = c + (size_t)i * n;
        for (k = 0; k < n; k++) {
            double aik = a[(size_t)i * n + k];
            const double *bk = b + (size_t)k * n;
            if (aik == 0.0) continue;
            for (j = 0; j < n; j++) ci[j] += aik * bk[j];
        }
    }
}

int bagwec_phi_functions(const double *a, int n, double *e, double *p1, double *p2,
                         double *p3, double *work) {
    size_t nn = (size_t)n * (size_t)n, q;
    double *scaled = work, *power = work + nn, *tmp = work + 2 * nn, *tmp2 = work + 3 * nn;
    double norm = 0.0, scale, fact;
    int i, j, k, s = 0;
    for (j = 0; j < n; j++) {
        double col = 0.0;
        for (i = 0; i < n; i++) col += fabs(a[(size_t)i * n + j]);
        if (!(col <= DBL_MAX)) return -1;
        if (col > norm) norm = col;
    }
    while (norm / ldexp(1.0, s) > 0.5) s++;
    scale = ldexp(1.0, -s);
    for (q = 0; q < nn; q++) scaled[q] = a[q] * scale;
    /* Taylor: e = sum A^k / k!, p1 = sum A^k / (k+1)!, p2 = sum A^k / (k+2)!,
     * p3 = sum A^k / (k+3)! */
    memset(e, 0, sizeof(double) * nn);
    if (p3) memset(p3, 0, sizeof(double) * nn);
    memset(p1, 0, sizeof(double) * nn);
    memset(p2, 0, sizeof(double) * nn);
    memset(power, 0, sizeof(double) * nn);
    for (i = 0; i < n; i++) power[(size_t)i * n + i] = 1.0;
    fact = 1.0;  /* k! */
    for (k = 0; k <= TAYLOR_DEGREE; k++) {
        double c0 = 1.0 / fact, c1 = c0 / (k + 1.0), c2 = c1 / (k + 2.0), c3 = c2 / (k + 3.0);
        for (q = 0; q < nn; q++) {
            e[q] += c0 * power[q];
            p1[q] += c1 * power[q];
            p2[q] += c2 * power[q];
        }
        if (p3)
            for (q = 0; q < nn; q++) p3[q] += c3 * power[q];
        if (k < TAYLOR_DEGREE) {
            matmul(scaled, power, tmp, n);
            memcpy(power, tmp, sizeof(double) * nn);
            fact *= (k + 1.0);
        }
    }
    /* s doublings; all matrices are functions of A and commute */
    for (k = 0; k < s; k++) {
        if (p3) {  /* phi_3(2A) = (e^A phi_3(A) + phi_1(A) / 2 + phi_2(A) + phi_3(A)) / 8 */
            matmul(e, p3, tmp, n);
            for (q = 0; q < nn; q++)
                p3[q] = 0.125 * (tmp[q] + 0.5 * p1[q] + p2[q] + p3[q]);
        }
        matmul(p1, p1, tmp, n);                        /* phi_1^2 */
        for (q = 0; q < nn; q++) p2[q] = 0.25 * (tmp[q] + 2.0 * p2[q]);
        memcpy(tmp2, e, sizeof(double) * nn);
        for (i = 0; i < n; i++) tmp2[(size_t)i * n + i] += 1.0;  /* e + I */
        matmul(tmp2, p1, tmp, n);
        for (q = 0; q < nn; q++) p1[q] = 0.5 * tmp[q];
        matmul(e, e, tmp, n);
        memcpy(e, tmp, sizeof(double) * nn);
    }
    for (q = 0; q < nn; q++)
        if (!(fabs(e[q]) <= DBL_MAX && fabs(p1[q]) <= DBL_MAX && fabs(p2[q]) <= DBL_MAX
              && (!p3 || fabs(p3[q]) <= DBL_MAX)))
            return -1;
    return 0;
}
