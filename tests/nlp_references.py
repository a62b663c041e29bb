"""The reference for the optimizers' assembled derivatives: CasADi's own AD of the whole NLP."""

import casadi as ca
import numpy as np


def assert_assembled_derivatives_match_ad(problem, duration_index: int, seed: int) -> None:
    """jac_g and hess_lag that `problem` assembles from its point blocks equal CasADi's
    Jacobian and Hessian of the NLP it hands IPOPT, at a random point (the duration at
    p[duration_index] set to 2 s) and random multipliers."""
    nlp = problem._nlp
    rng = np.random.default_rng(seed)
    x = rng.standard_normal(nlp["x"].numel()) * 0.3 + 1.0
    p = rng.standard_normal(nlp["p"].numel())
    p[duration_index] = 2.0
    lam_f, lam_g = 0.7, rng.standard_normal(nlp["g"].numel())
    reference_jac = ca.Function("j", [nlp["x"], nlp["p"]], [ca.jacobian(nlp["g"], nlp["x"])])
    lagrangian = lam_f * nlp["f"] + ca.dot(ca.DM(lam_g), nlp["g"])
    reference_hess = ca.Function("h", [nlp["x"], nlp["p"]],
                                 [ca.triu(ca.hessian(lagrangian, nlp["x"])[0])])
    jac = problem._options["jac_g"](x, p)[1]
    hess = problem._options["hess_lag"](x, p, lam_f, lam_g)
    assert np.allclose(jac.full(), reference_jac(x, p).full(), rtol=1e-9, atol=1e-9)
    assert np.allclose(hess.full(), reference_hess(x, p).full(), rtol=1e-8, atol=1e-8)
