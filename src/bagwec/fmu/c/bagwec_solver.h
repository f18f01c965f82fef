/* Matrix functions of the bagwec FMU's exponential integrator (bagwec_step.h).
 *
 * e^{A}, phi_1(A) = (e^A - I) A^-1, phi_2(A) = (e^A - I - A) A^-2 and
 * phi_3(A) = (e^A - I - A - A^2 / 2) A^-3 of a dense matrix, for
 * A = h L, L the Jacobian of the model at its equilibrium. Generic: no model data here.
 */
#ifndef BAGWEC_SOLVER_H
#define BAGWEC_SOLVER_H

/* Size (doubles) of the work array of bagwec_phi_functions. */
#define BAGWEC_PHI_WORK(n) (4 * (n) * (n))

/* e^A, phi_1(A), phi_2(A) and (p3 not NULL) phi_3(A) of the row-major n x n matrix A by
 * scaling (||A / 2^s||_1 <= 1/2), a Taylor series of degree 14 and s doublings
 *   e^{2A} = (e^A)^2,  phi_1(2A) = (e^A + I) phi_1(A) / 2,  phi_2(2A) = (phi_1(A)^2 + 2 phi_2(A)) / 4,
 *   phi_3(2A) = (e^A phi_3(A) + phi_1(A) / 2 + phi_2(A) + phi_3(A)) / 8.
 * work: BAGWEC_PHI_WORK(n) doubles. Returns 0, or -1 if A is not finite. */
int bagwec_phi_functions(const double *a, int n, double *e, double *p1, double *p2,
                         double *p3, double *work);

#endif
