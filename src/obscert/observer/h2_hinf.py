"""H2 and H-infinity observer designs: a structured candidate first, else the LMI layer;
verified without either.

Each design first tries the structured solution of its LMI
(:mod:`obscert.observer.riccati_designs`): for ``"h2"`` the Kalman gain, for ``"hinf"`` the
H-infinity filter Riccati equation with its level bisected on solvability.  The candidate
goes through exactly the verification below; only when it is missing or fails does the SDP
run.  ``verification["structured"]`` records what the candidate did (and why it failed).

* ``"h2"``: :func:`obscert.lmi.h2.h2_observer_lmi` minimises ``trace(W X_L)`` of the error
  covariance (Anderson & Moore, "Optimal Filtering", 1979, ch. 5); the design is verified by
  a stability certificate of ``A - L C`` and the cost recomputed from one Lyapunov equation
  (:func:`obscert.filters.h2_norm.h2_norm_observer`).
* ``"hinf"``: :func:`obscert.lmi.hinf_observer.hinf_observer_lmi` bounds the H-infinity norm of the
  error system from ``d = [w; v]`` (``B_w = [G, 0]``, ``D_w = [0, I_p]``) to ``z = E e``
  (:func:`obscert.filters.h2_norm.error_system`); the level ``gamma`` is proven just above the
  computed norm by a verified bounded-real certificate
  (:mod:`obscert.observer.gamma_certificate`), whose matrix is the design's ``P``.

The stability certificate is the solver's ``P`` when it verifies
(:func:`obscert.verify.verify_lyapunov`), else the solution of one Lyapunov (Stein)
equation of the balanced closed loop.  The whole design is then re-checked by
:func:`obscert.observer.design_check.check_design`; a gain that fails is ``"inconclusive"``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..arrays import frozen, frozen_or_none
from ..errors import ModelError
from ..filters.discretization import noise_input_matrix
from ..system import LinearSystem, as_real_matrix
from .design import DesignVerdict, ObserverDesign

__all__ = ["h2_design", "hinf_design"]


def _stability_certificate(sys: LinearSystem, L: NDArray, P: NDArray | None) -> tuple[NDArray | None, Any]:
    """``P`` if it verifies ``A - L C`` stable, else a Lyapunov (Stein) solution that does.

    The fallback solves ``F_b' P_b + P_b F_b = -I`` (discrete ``F_b' P_b F_b - P_b = -I``) for
    the balanced closed loop ``F_b = D^{-1} (A - L C) D`` and maps back ``P = D^{-1} P_b D^{-1}``.
    """
    import scipy.linalg as sla

    from ..structure.balance import balance_pair
    from ..verify import verify_lyapunov

    chk = None
    if P is not None:
        chk = verify_lyapunov(sys.A, sys.C, P, L, dt=sys.dt)
        if chk.ok:
            return P, chk
    bal = balance_pair(sys.A, sys.C)
    d = np.asarray(bal.state_scale)
    Fb = (np.asarray(sys.A - L @ sys.C) * d[None, :]) / d[:, None]
    eye = np.eye(sys.n)
    try:
        Pb = (sla.solve_discrete_lyapunov(Fb.T, eye) if sys.discrete
              else sla.solve_continuous_lyapunov(Fb.T, -eye))
    except (np.linalg.LinAlgError, ValueError):
        return P, chk
    Pb = 0.5 * (Pb + Pb.T)
    P2 = bal.gram_to_original(Pb)
    chk2 = verify_lyapunov(sys.A, sys.C, P2, L, dt=sys.dt)
    return (P2, chk2) if chk2.ok else (P, chk)


def _norm_design(sys: LinearSystem, objective: str, L: Any, P: Any, bound: float | None,
                 outcome: Any, details: Any, noise: dict[str, NDArray], failure: str) -> ObserverDesign:
    base: dict[str, Any] = dict(objective=objective, systems=(sys,), outcome=outcome,
                                details=details, noise={k: frozen(v) for k, v in noise.items()})
    if L is None or failure:
        return ObserverDesign(verdict=DesignVerdict.INCONCLUSIVE, reason=failure or "no gain",
                              verification={"mode": "rigorous-float"}, **base)
    from .design_check import check_design

    L = np.asarray(L, dtype=float)
    P_, _ = _stability_certificate(sys, L, None if P is None else np.asarray(P))
    trial = ObserverDesign(verdict=DesignVerdict.DESIGNED, reason="", L=frozen(L),
                           P=frozen_or_none(P_), bound=bound,
                           closed_loop_eigenvalues=frozen(np.linalg.eigvals(sys.A - L @ sys.C)),
                           verification={"mode": "rigorous-float"}, **base)
    chk = check_design(trial, "rigorous-float")
    verification = {"mode": "rigorous-float", **chk.to_dict()}
    if chk.ok:
        object.__setattr__(trial, "verification", verification)
        return trial
    return ObserverDesign(verdict=DesignVerdict.INCONCLUSIVE, L=frozen(L), P=frozen_or_none(P_),
                          bound=bound, verification=verification,
                          reason="the gain failed verification: " + chk.reason, **base)


def h2_design(sys: LinearSystem, *, Q: Any, R: Any, G: Any, N: Any, weight: Any,
              settings: Any) -> ObserverDesign:
    """The H2-optimal gain of :func:`obscert.lmi.h2.h2_observer_lmi`, verified.

    Parameters
    ----------
    sys : LinearSystem
    Q, R : array_like
        Process and measurement noise covariances (both required).
    G : array_like or None
        Noise input matrix; default (:func:`obscert.filters.discretization.noise_input_matrix`, as in
        :func:`obscert.kalman_filter`) ``sys.B`` when ``Q`` is ``m x m``, the identity when
        ``Q`` is ``n x n``.
    N, weight : array_like or None
        Cross covariance and cost weight ``W``.
    settings : ClarabelSettings or None

    Returns
    -------
    ObserverDesign
        ``noise`` holds ``G``, ``Q``, ``R`` (and ``N``, ``weight``) for the re-check.

    Raises
    ------
    ModelError
        Without ``Q`` or ``R``, or without ``G`` for a ``Q`` that is neither ``m x m`` nor
        ``n x n``.
    """
    from ..lmi.h2 import h2_observer_lmi

    if Q is None or R is None:
        raise ModelError("objective 'h2' needs the noise covariances Q and R")
    G = noise_input_matrix(sys, G, Q)
    noise = {"G": np.asarray(G, float), "Q": np.asarray(Q, float), "R": np.asarray(R, float)}
    if N is not None:
        noise["N"] = np.asarray(N, float)
    if weight is not None:
        noise["weight"] = np.asarray(weight, float)
    # --- structured route: the Kalman gain, verified as the SDP's (obscert.observer.riccati_designs)
    from .riccati_designs import h2_candidate

    cand = h2_candidate(sys, G=noise["G"], Q=noise["Q"], R=noise["R"], N=noise.get("N"),
                        weight=noise.get("weight"))
    structured = cand.to_dict()
    if cand.ok:
        design = _norm_design(sys, "h2", cand.L, None, cand.bound, None, cand, noise, "")
        if design.designed:
            design.verification["structured"] = structured
            return design
        structured["failed"] = design.reason
    # --- end of the structured route: the SDP
    res = h2_observer_lmi(sys.A, sys.C, G, Q, R, N, discrete=sys.discrete, weight=weight,
                          settings=settings)
    design = _norm_design(sys, "h2", res.L, res.P, res.bound if res.ok else None, res.outcome, res,
                          noise, res.reason)
    design.verification["structured"] = structured
    return design


def hinf_design(sys: LinearSystem, *, G: Any, E: Any, settings: Any) -> ObserverDesign:
    """An H-infinity gain with a confirmed level ``gamma``.

    Disturbances ``d = [w; v]``: ``B_w = [G, 0]``, ``D_w = [0, I_p]``; ``z = E e`` (default I).

    Parameters
    ----------
    sys : LinearSystem
    G : array_like or None
        Disturbance input matrix; default (:func:`obscert.filters.discretization.noise_input_matrix`)
        ``sys.B``, or the identity when the system has no inputs.
    E : array_like or None
        Performance output; default the identity.
    settings : ClarabelSettings or None

    Returns
    -------
    ObserverDesign
        ``bound`` is the smallest level just above the computed closed-loop norm that a
        verified bounded-real certificate proves
        (:func:`obscert.observer.gamma_certificate.gamma_certificate`); ``P`` is that
        certificate's matrix (it proves stability as well).

    Raises
    ------
    ModelError
        For a ``G`` of the wrong shape.
    """
    from ..lmi.hinf_observer import hinf_observer_lmi
    from .gamma_certificate import gamma_certificate

    g = noise_input_matrix(sys, G)
    e = np.eye(sys.n) if E is None else as_real_matrix("E", E, (None, sys.n))
    Bw = np.hstack([g, np.zeros((sys.n, sys.p))])
    Dw = np.hstack([np.zeros((sys.p, g.shape[1])), np.eye(sys.p)])
    noise = {"B_w": Bw, "D_w": Dw, "E": e}
    # --- structured route: the H-infinity filter Riccati equation (obscert.observer.riccati_designs)
    from .riccati_designs import hinf_candidate

    cand = hinf_candidate(sys, G=g, E=e)
    structured = cand.to_dict()
    if cand.ok and cand.L is not None:
        got = gamma_certificate(sys.A, sys.C, cand.L, Bw, Dw, e, discrete=sys.discrete)
        if got.gamma is not None:
            design = _norm_design(sys, "hinf", cand.L, got.P, got.gamma, None, cand, noise, "")
            if design.designed:
                design.verification["structured"] = structured
                return design
            structured["failed"] = design.reason
        else:
            structured["failed"] = got.reason
    # --- end of the structured route: the SDP
    res = hinf_observer_lmi(sys.A, sys.C, Bw, Dw, e, discrete=sys.discrete, settings=settings)
    gamma, P, failure = None, res.P, res.reason
    if res.ok and res.L is not None:
        hint = None if res.P is None else (np.asarray(res.P), float(res.level))
        cert = gamma_certificate(sys.A, sys.C, res.L, Bw, Dw, e, discrete=sys.discrete, lmi=hint)
        gamma, failure = cert.gamma, cert.reason
        if cert.P is not None:
            P = cert.P
    design = _norm_design(sys, "hinf", res.L, P, gamma, res.outcome, res, noise, failure)
    design.verification["structured"] = structured
    return design
