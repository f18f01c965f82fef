/* Dense LU and the ROS2 W-method step of the bagwec Co-Simulation FMU. */
#ifndef BAGWEC_SOLVER_H
#define BAGWEC_SOLVER_H

/* LU with partial pivoting of the row-major n x n matrix a (in place); 0 ok, -1 singular. */
int bagwec_lu_factor(double *a, int *piv, int n);
/* Solve (LU) x = b in place. */
void bagwec_lu_solve(const double *lu, const int *piv, int n, double *b);

/* ROS2 (Verwer, Spee, Blom, Hundsdorfer 1999), gamma = 1 + 1/sqrt(2), W = I - gamma h J:
 *   W k1 = f(t, x),  W k2 = f(t + h, x + h k1) - 2 k1,  x+ = x + 3/2 h k1 + 1/2 h k2.
 * Order 2 for any matrix J (a W-method), L-stable when J is the exact Jacobian. */
#define BAGWEC_ROS2_GAMMA 1.7071067811865475

#endif
