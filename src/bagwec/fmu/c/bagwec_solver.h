/* Matrix functions and the exponential (ETD2RK) step of the bagwec Co-Simulation FMU.
 *
 * With L the Jacobian of the right-hand side at the static equilibrium (zero input, the
 * current PTO conductance) and phi_1(z) = (e^z - 1)/z, phi_2(z) = (e^z - 1 - z)/z^2,
 * Cox & Matthews' ETD2RK step of size h (N = f - L x the remainder, L exact in it) is
 *   a   = e^{hL} x + h phi_1(hL) N(t, x)        = x + A1 f(t, x)
 *   x+  = a + h phi_2(hL) (N(t + h, a) - N(t, x)) = x + B0 f(t, x) + A2 f(t + h, a)
 * with A1 = h phi_1(hL), A2 = h phi_2(hL), B0 = h phi_1(hL) - h phi_2(hL) e^{hL}.
 * Exact for linear constant-coefficient systems with constant forcing, second order in
 * general (stiff order 2): the stiff linear dynamics cost nothing, the error comes from the
 * time variation of the forcing and from the nonlinearity.
 */
#ifndef BAGWEC_SOLVER_H
#define BAGWEC_SOLVER_H

/* Size (doubles) of the work array of bagwec_phi_functions. */
#define BAGWEC_PHI_WORK(n) (4 * (n) * (n))

/* e^A, phi_1(A), phi_2(A) of the row-major n x n matrix A by scaling (||A / 2^s||_1 <= 1/2),
 * a Taylor series of degree 14 and s doublings
 *   e^{2A} = (e^A)^2,  phi_1(2A) = (e^A + I) phi_1(A) / 2,  phi_2(2A) = (phi_1(A)^2 + 2 phi_2(A)) / 4.
 * work: BAGWEC_PHI_WORK(n) doubles. Returns 0, or -1 if A is not finite. */
int bagwec_phi_functions(const double *a, int n, double *e, double *p1, double *p2,
                         double *work);

#endif
