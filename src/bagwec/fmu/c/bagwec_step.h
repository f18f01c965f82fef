/* The Co-Simulation step of the bagwec FMU: ETD2RK (Cox & Matthews 2002) over the model.
 *
 * With L the Jacobian of the right-hand side at the static equilibrium (zero input, the
 * PTO conductance in use) and phi_1(z) = (e^z - 1)/z, phi_2(z) = (e^z - 1 - z)/z^2, the
 * step of size h (N = f - L x the remainder, L exact in it) is
 *   a   = e^{hL} x + h phi_1(hL) N(t, x)        = x + A1 f(t, x)
 *   x+  = a + h phi_2(hL) (N(t + h, a) - N(t, x)) = x + B0 f(t, x) + A2 f(t + h, a)
 * with A1 = h phi_1(hL), A2 = h phi_2(hL), B0 = h phi_1(hL) - h phi_2(hL) e^{hL}.
 * Exact for linear constant-coefficient systems with constant forcing, second order in
 * general (stiff order 2): the stiff linear dynamics cost nothing, the error comes from the
 * time variation of the forcing and from the nonlinearity. The matrix functions are those
 * of bagwec_solver.h; the matrices of the last two step sizes are kept (bw_step_work in
 * bagwec_model.h). Far from the equilibrium, where J(x) is far stiffer than L, sub-steps go
 * to a stiff fallback instead: RODAS3 (a Rosenbrock method of order 3) with the Jacobian at
 * the current state (bagwec_step.c, ros_interval).
 */
#ifndef BAGWEC_STEP_H
#define BAGWEC_STEP_H

#include "bagwec_model.h"

/* Most sub-steps of one communication step (H / step_size rounded up): a longer step is
 * refused with BW_ERROR (1e6 sub-steps: 25 000 s at the default step_size, about 20 s of
 * computing; the bound keeps a call finite and its count inside a long). */
#define BW_MAX_SUBSTEPS 1000000.0

/* Advance m from t (its current time) by the communication step H > 0 in sub-steps of at
 * most the parameter step_size. BW_OK; BW_DISCARD if the state left the model's domain or
 * a validity limit (logged, the state kept at t, the simulation marked terminated);
 * BW_ERROR for an invalid call (fn names the FMI function in the message): a terminated
 * simulation, t or H not finite, H <= 0, t not the FMU's time, t + H beyond a defined
 * stop time, more than BW_MAX_SUBSTEPS sub-steps, or a sub-step on which the stiff fallback
 * needed more than BW_ROS_MAX_STEPS (bagwec_step.c) tries. */
/* At the end of initialisation (Co-Simulation): L for the conductance in use and the step
 * matrices for h = step_size, so that the first fmi*DoStep does no matrix work (a
 * communication step that is a multiple of step_size uses them). BW_OK or BW_ERROR. */
bw_status bw_step_prepare(bw_model *m);

/* Does the step relinearise for conductance g, L being at g_lin (< 0: none)? */
int bw_step_needs_relinearisation(double g, double g_lin, double g_nominal);

bw_status bw_do_step(bw_model *m, double t, double H, const char *fn);

#endif
