"""Dense convex QPs with box bounds, min 1/2 x'Hx + g'x s.t. lb <= x <= ub, by a primal
active-set method (Nocedal and Wright, Algorithm 16.3, on bounds only): the variables of the
working set are fixed at their bounds, the others take the Newton step of the reduced
problem (one Cholesky factorization of their Hessian block) cut at the first bound it
crosses, which joins the working set; at a stationary point, the bounds whose multiplier has
the wrong sign leave it. Each iterate is feasible and the objective never rises, so it ends
at the solution in finitely many steps. The MPC's condensed QP (pamarm.controllers.mpc) has
only box bounds; started from its shifted previous solution (x0 = 0 there), the working set
begins as the bounds that solution holds, and a sample takes a few iterations.
"""

from dataclasses import dataclass

import numpy as np
from scipy.linalg import cho_factor, cho_solve

MAX_ITERATIONS = 500


@dataclass
class BoxQpResult:
    """The solution x, iterations taken (factorizations), and whether it is optimal."""

    x: np.ndarray
    iterations: int
    converged: bool


def solve_box_qp(H, g, lower, upper, x0=None, tolerance=1e-9) -> BoxQpResult:
    """Minimize 1/2 x'Hx + g'x over lower <= x <= upper (H symmetric positive definite),
    from x0 (default 0) projected onto the box. A bound's multiplier counts as of the right
    sign down to -tolerance (1 + max|g|)."""
    H, g = np.asarray(H, dtype=float), np.asarray(g, dtype=float)
    lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
    x = np.clip(np.zeros_like(g) if x0 is None else np.asarray(x0, dtype=float), lower, upper)
    at_lower, at_upper = x <= lower, x >= upper
    threshold = tolerance * (1.0 + np.max(np.abs(g), initial=0.0))
    stationary = False
    for iteration in range(1, MAX_ITERATIONS + 1):
        if stationary:
            gradient = H @ x + g
            leave_lower = at_lower & (gradient < -threshold)
            leave_upper = at_upper & (gradient > threshold)
            if not (leave_lower.any() or leave_upper.any()):
                return BoxQpResult(x, iteration - 1, True)
            at_lower &= ~leave_lower
            at_upper &= ~leave_upper
        free = ~(at_lower | at_upper)
        target = x.copy()
        if free.any():
            rhs = g[free] + H[np.ix_(free, ~free)] @ x[~free]
            target[free] = -cho_solve(cho_factor(H[np.ix_(free, free)], check_finite=False), rhs,
                                      check_finite=False)
        step = target - x
        ratio = np.full_like(x, np.inf)
        down, up = free & (step < 0.0), free & (step > 0.0)
        ratio[down] = (lower[down] - x[down]) / step[down]
        ratio[up] = (upper[up] - x[up]) / step[up]
        alpha = min(1.0, float(ratio.min()))
        stationary = alpha >= 1.0
        if stationary:
            x = target
            continue
        blocking = ratio <= alpha
        x = np.clip(x + alpha * step, lower, upper)
        at_lower |= blocking & down
        at_upper |= blocking & up
        x[blocking & down] = lower[blocking & down]
        x[blocking & up] = upper[blocking & up]
    return BoxQpResult(x, MAX_ITERATIONS, False)
