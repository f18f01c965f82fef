/* Dense LU for the ROS2 step of the bagwec FMU (see bagwec_solver.h). */
#include "bagwec_solver.h"

#include <math.h>

int bagwec_lu_factor(double *a, int *piv, int n) {
    int i, j, k;
    for (k = 0; k < n; k++) {
        int p = k;
        double big = fabs(a[k * n + k]);
        for (i = k + 1; i < n; i++) {
            if (fabs(a[i * n + k]) > big) { big = fabs(a[i * n + k]); p = i; }
        }
        piv[k] = p;
        if (!(big > 0.0)) return -1;
        if (p != k) {
            for (j = 0; j < n; j++) {
                double t = a[k * n + j]; a[k * n + j] = a[p * n + j]; a[p * n + j] = t;
            }
        }
        for (i = k + 1; i < n; i++) {
            double l = a[i * n + k] / a[k * n + k];
            a[i * n + k] = l;
            if (l != 0.0) {
                for (j = k + 1; j < n; j++) a[i * n + j] -= l * a[k * n + j];
            }
        }
    }
    return 0;
}

void bagwec_lu_solve(const double *lu, const int *piv, int n, double *b) {
    int i, j;
    for (i = 0; i < n; i++) {
        int p = piv[i];
        if (p != i) { double t = b[i]; b[i] = b[p]; b[p] = t; }
    }
    for (i = 1; i < n; i++) {
        double s = b[i];
        for (j = 0; j < i; j++) s -= lu[i * n + j] * b[j];
        b[i] = s;
    }
    for (i = n - 1; i >= 0; i--) {
        double s = b[i];
        for (j = i + 1; j < n; j++) s -= lu[i * n + j] * b[j];
        b[i] = s / lu[i * n + i];
    }
}
