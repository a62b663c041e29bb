"""Derivatives of the Euler-Lagrange residual at one collocation point, built once as SX.

The residual r(q, qd, p, a) = M a + C qd + G + F + D qd (Seed Eq. 6.24) is the only
expensive part of the collocation NLP. Through an MX map CasADi differentiates it again
at every call; here its Jacobian and the Hessian of lam . r are SX Functions built once,
mapped over the points and, optionally, compiled to C (gcc -O1, cached on a content hash).

Hessian modes (the Jacobian is exact in all, so the solution is the same; the inexact ones
are inexact Newton steps):
- "exact": all of lam . r;
- "coupled": gravity and PAM forces, plus the inertial curvature that couples q with a
  (d/dq of M(q) lam) and qd with itself (the Coriolis forces are quadratic in qd); the
  inertial curvature in q alone and across q and qd (second derivatives of M and C in q)
  is dropped: cheaper per iteration than "exact" and superlinear at the end, but over
  several reaches not fewer iterations than "static" (docs/optimize.md);
- "static": gravity and PAM forces only (the inertial curvature of M(q) a + C qd, small in
  reaches of a second or more, dropped): cheapest, but converges linearly.
"""

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..errors import InputError
from ..native import generated_source, shared_library
from ..plant import StateLayout
from ..units import P_ATM

HESSIANS = ("exact", "coupled", "static")

@dataclass
class PointDerivatives:
    """residual(w), jacobian(w, r) -> dr/dw, hessian(w, lam) -> triu d2(lam . r)/dw2, with
    w = [z (scaled q, qd, p), a (scaled)]; sparsity patterns of the last two. The Jacobian
    is named and called as CasADi's own (jac_pam_residual), so a compiled residual keeps
    its derivatives."""

    residual: ca.Function
    jacobian: ca.Function
    hessian: ca.Function
    jacobian_sparsity: ca.Sparsity
    hessian_sparsity: ca.Sparsity


def point_derivatives(model, scales, acceleration_scale: float = 1.0,
                      force_scale: float = 1.0, hessian: str = "exact",
                      compiled: bool = False) -> PointDerivatives:
    """The residual's point Functions for an ArmModel, on scaled variables.

    scales: scales of q, qd, p (3 n); the residual is divided by force_scale.
    """
    if hessian not in HESSIANS:
        raise InputError("hessian", hessian, f"one of {HESSIANS}")
    n = model.n_q
    states = StateLayout(n, spool=False)                 # w = [q; qd; p; a]
    w = ca.SX.sym("w", states.size + n)
    scaled = ca.DM(np.asarray(scales, dtype=float)[:states.size]) * w[:states.size]
    q, qd, p = scaled[states.q], scaled[states.qd], scaled[states.p]
    a = acceleration_scale * w[states.size:]
    payload = model.description.payload_mass
    static = model.gravity(q, payload) + model.pam_forces(q, p - P_ATM)
    residual = (model.inertial_forces(q, qd, a) + static + ca.DM(model.damping) * qd) \
        / force_scale
    lam = ca.SX.sym("lam", n)
    jac = ca.jacobian(residual, w)
    if hessian == "exact":
        hess = ca.hessian(ca.dot(lam, residual), w)[0]
    else:
        hess = ca.hessian(ca.dot(lam, static) / force_scale, w)[0]
    if hessian == "coupled":
        inertial = ca.dot(lam, model.inertial_forces(q, qd, a)) / force_scale
        accelerations = slice(states.size, None)
        w_q, w_qd, w_a = w[states.q], w[states.qd], w[accelerations]
        q_a = ca.jacobian(ca.gradient(inertial, w_a), w_q)      # rows a, columns q
        blocks = ca.SX(w.numel(), w.numel())
        blocks[accelerations, states.q] = q_a
        blocks[states.q, accelerations] = q_a.T
        blocks[states.qd, states.qd] = ca.hessian(inertial, w_qd)[0]
        hess = hess + blocks
    hess = ca.triu(hess)
    functions = [ca.Function("pam_residual", [w], [residual], ["w"], ["r"], {"cse": True}),
                 ca.Function("jac_pam_residual", [w, ca.SX.sym("out_r", n)], [jac],
                             ["w", "out_r"], ["jac_r_w"], {"cse": True}),
                 ca.Function("pam_residual_hess", [w, lam], [hess], ["w", "lam"], ["H"],
                             {"cse": True})]
    if compiled:
        functions = _compiled(functions)
    return PointDerivatives(*functions, jac.sparsity(), hess.sparsity())


def equilibrium_derivatives(plant, q_scale: float, p_scale: float,
                            compiled: bool = False) -> PointDerivatives:
    """The static balance's point Functions (pamarm.optimize.quasistatic): w = [q / q_scale;
    p / p_scale] (absolute pressures), r = G(q) + F(L0 + q, p - P_ATM) in N (Seed Eqs.
    5.21-5.22, the plant's payload), its Jacobian and the exact Hessian of lam . r (gravity,
    ossicles and PAM forces only: small, no inertia)."""
    n = plant.n
    w = ca.SX.sym("w", 2 * n)
    q, p = q_scale * w[:n], p_scale * w[n:]
    model = plant.model
    residual = model.gravity(q, plant.payload) + model.pam_forces(q, p - P_ATM)
    lam = ca.SX.sym("lam", n)
    jac = ca.jacobian(residual, w)
    hess = ca.triu(ca.hessian(ca.dot(lam, residual), w)[0])
    functions = [ca.Function("equilibrium_residual", [w], [residual], ["w"], ["r"],
                             {"cse": True}),
                 ca.Function("jac_equilibrium_residual", [w, ca.SX.sym("out_r", n)], [jac],
                             ["w", "out_r"], ["jac_r_w"], {"cse": True}),
                 ca.Function("equilibrium_residual_hess", [w, lam], [hess], ["w", "lam"],
                             ["H"], {"cse": True})]
    if compiled:
        functions = _compiled(functions, "equilibrium_point")
    return PointDerivatives(*functions, jac.sparsity(), hess.sparsity())


def _compiled(functions, name="pam_point"):
    """The Functions from one shared library, generated and compiled (gcc -O1) on a cache miss."""
    library = shared_library(name, generated_source(name, functions), "optimize", ("-O1",))
    return [ca.external(f.name(), str(library)) for f in functions]


def scatter_blocks(sparsity, values, count, row_of, column_of, shape):
    """`count` point blocks of one sparsity (their nonzeros stacked in `values`, as a
    mapped point Function returns them) placed in an NLP-size sparse MX: block k's entry
    (i, j) goes to (row_of(k, i), column_of(k, j)). How the point Jacobians and Hessians
    reach IPOPT's jac_g and hess_lag."""
    rows, cols = (np.array(v) for v in sparsity.get_triplet())
    big_rows = np.concatenate([row_of(k, rows) for k in range(count)])
    big_cols = np.concatenate([column_of(k, cols) for k in range(count)])
    order = ca.DM.triplet(big_rows.tolist(), big_cols.tolist(),
                          ca.DM(np.arange(big_rows.size, dtype=float)), *shape)
    permutation = np.asarray(order.nonzeros(), dtype=int)
    return ca.MX(order.sparsity(), values.nz[permutation.tolist()])


def assembled_jacobian(name, derivatives, n, points, x, p, g, g_other, W, residual_row,
                       point_column):
    """IPOPT's jac_g of an NLP whose `points` point residuals (n rows each, from row
    residual_row of g, point k's inputs the column W[:, k] at the NLP indices point_column(k,
    local)) are evaluated by `derivatives`: CasADi's Jacobian of the other rows g_other plus
    the point Jacobians scattered into place, so no Jacobian is taken through the residuals."""
    blocks = derivatives.jacobian.map(points)(W, ca.MX(n, points))
    scattered = scatter_blocks(derivatives.jacobian_sparsity, blocks, points,
                               lambda k, i: residual_row + k * n + i, point_column,
                               (g.numel(), x.numel()))
    cheap = ca.Function(f"{name}_cheap_jac", [x, p], [ca.jacobian(g_other, x)]).expand()
    return ca.Function(f"{name}_jac_g", [x, p], [g, cheap(x, p) + scattered],
                       ["x", "p"], ["g", "jac_g_x"])


def assembled_hessian(name, derivatives, n, points, x, p, objective, g_other, W, residual_row,
                      point_column):
    """IPOPT's hess_lag of the same NLP (upper triangle): CasADi's Hessian of the objective and
    the other rows plus the point Hessians of lam . r, weighted by the residual rows'
    multipliers lam_g[residual_row:residual_row + n points]."""
    lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g_other.numel())
    multipliers = ca.reshape(lam_g[residual_row:residual_row + n * points], n, points)
    blocks = derivatives.hessian.map(points)(W, multipliers)
    scattered = scatter_blocks(derivatives.hessian_sparsity, blocks, points,
                               point_column, point_column, (x.numel(), x.numel()))
    lagrangian = lam_f * objective + ca.dot(lam_g, g_other)
    cheap = ca.Function(f"{name}_cheap_hess", [x, p, lam_f, lam_g],
                        [ca.triu(ca.hessian(lagrangian, x)[0])]).expand()
    return ca.Function(f"{name}_hess_lag", [x, p, lam_f, lam_g],
                       [cheap(x, p, lam_f, lam_g) + scattered],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
