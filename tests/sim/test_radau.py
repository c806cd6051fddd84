"""The in-project Radau IIA (sim.integrator.radau): its tableau, its order, stiff problems, and the
same steps and results as SciPy's Radau on Van der Pol and on the paper's transitions."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from scipy.integrate import OdeSolution, Radau, solve_ivp
from scipy.integrate._ivp import radau as scipy_radau

from planner.search.run import TimedRun, Visit
from sim.control.options import ControllerOptions
from sim.integrator import radau
from sim.integrator.radau import RadauIIA
from sim.integrator.solver import SolverSettings
from sim.model.kinematics import FloatArray
from sim.model.paper import paper_initial_state, paper_workspace
from sim.run.execute import execute

WS = paper_workspace()


def integrate(fun: radau.Fun, jac: radau.Fun, y0: FloatArray, t1: float,
              **kwargs: float) -> tuple[RadauIIA, list[float], list[radau.RadauInterpolant]]:
    ode = RadauIIA(fun, 0.0, y0, t1, jac=jac, **kwargs)
    ts, dense = [0.0], []
    while ode.status == "running":
        assert ode.step() is None
        ts.append(ode.t)
        dense.append(ode.dense_output())
    assert ode.status == "finished" and ode.t == t1
    return ode, ts, dense


def test_the_tableau_is_radau_iia_and_matches_scipy() -> None:
    # A^{-1} = T diag-block(mu_real, [[a, b], [-b, a]]) T^{-1} with mu_complex = a - i b
    a_inv = np.linalg.inv(radau._A)
    block = radau.TI @ a_inv @ radau.T
    mu = radau.MU_COMPLEX
    want = np.array([[radau.MU_REAL, 0, 0], [0, mu.real, -mu.imag], [0, mu.imag, mu.real]])
    assert np.allclose(block, want, atol=1e-12)
    # row sums of A are the nodes; b = last row (stiffly accurate); order conditions
    assert np.allclose(radau._A.sum(axis=1), radau.C, atol=1e-15)
    b = radau._A[2]
    for q in range(1, 6):
        assert pytest.approx(1.0 / q, abs=1e-14) == b @ radau.C ** (q - 1)
    for name in ("C", "E", "P", "T", "TI"):
        assert np.allclose(getattr(radau, name), getattr(scipy_radau, name), rtol=0, atol=1e-13)
    assert pytest.approx(scipy_radau.MU_REAL, abs=1e-13) == radau.MU_REAL
    assert abs(radau.MU_COMPLEX - scipy_radau.MU_COMPLEX) < 1e-13


def stiff_linear() -> tuple[FloatArray, FloatArray]:
    s = np.array([[1.0, 0.3, 0.0], [0.2, 1.0, 0.5], [0.0, 0.4, 1.0]])
    a = s @ np.diag([-1.0, -30.0, -2000.0]) @ np.linalg.inv(s)
    return a, s


def test_order_five_on_a_stiff_linear_system() -> None:
    """Fixed steps (loose tolerances, ``max_step`` = ``first_step`` = h): the Newton iteration
    is exact on a linear problem, so the global error is the method's, ``O(h^5)``."""
    a, _ = stiff_linear()
    y0 = np.array([1.0, -1.0, 2.0])
    exact = _expm(a) @ y0
    errors = []
    hs = [1 / 8, 1 / 16, 1 / 32, 1 / 64]
    for h in hs:
        ode, ts, _ = integrate(lambda t, y: a @ y, lambda t, y: a, y0, 1.0, rtol=1e3,
                               atol=1e3, first_step=h, max_step=h)
        assert np.allclose(np.diff(ts), h, rtol=1e-9)
        errors.append(float(np.abs(ode.y - exact).max()))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 4.6) and np.all(orders < 5.6), (errors, orders)


def _expm(a: FloatArray) -> FloatArray:
    lam, v = np.linalg.eig(a)
    return np.asarray((v @ np.diag(np.exp(lam)) @ np.linalg.inv(v)).real)


def vdp(mu: float) -> tuple[radau.Fun, radau.Fun]:
    def fun(t: float, y: FloatArray) -> FloatArray:
        return np.array([y[1], mu * ((1.0 - y[0] ** 2) * y[1] - y[0])])

    def jac(t: float, y: FloatArray) -> FloatArray:
        return np.array([[0.0, 1.0], [mu * (-2.0 * y[0] * y[1] - 1.0), mu * (1.0 - y[0] ** 2)]])

    return fun, jac


def test_van_der_pol_converges_with_the_tolerance() -> None:
    fun, jac = vdp(10.0)
    y0, t1 = np.array([2.0, 0.0]), 10.0
    ref = solve_ivp(fun, (0.0, t1), y0, method="Radau", jac=jac, rtol=1e-11, atol=1e-11).y[:, -1]
    errs = []
    for tol in (1e-4, 1e-6, 1e-8):
        ode, _, _ = integrate(fun, jac, y0, t1, rtol=tol, atol=tol, first_step=1e-4)
        errs.append(float(np.abs(ode.y - ref).max()))
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-5


@pytest.mark.parametrize("mu", [5.0, 50.0])
def test_van_der_pol_takes_scipys_steps(mu: float) -> None:
    fun, jac = vdp(mu)
    y0, t1 = np.array([2.0, 0.0]), 10.0 if mu > 10 else 20.0
    ode, ts, dense = integrate(fun, jac, y0, t1, rtol=1e-6, atol=1e-9, first_step=1e-5)
    ref = Radau(fun, 0.0, y0, t1, rtol=1e-6, atol=1e-9, first_step=1e-5, jac=jac)
    ref_ts = [0.0]
    while ref.status == "running":
        ref.step()
        ref_ts.append(ref.t)
    # the same decisions; step sizes differ by rounding only (the tableau is derived here),
    # which over thousands of stiff steps may shift a few rejections
    assert len(ts) == pytest.approx(len(ref_ts), rel=5e-3)
    for ours, theirs in ((ode.nfev, ref.nfev), (ode.njev, ref.njev), (ode.nlu, ref.nlu)):
        assert ours == pytest.approx(theirs, rel=2e-2)
    assert np.allclose(ts[:100], ref_ts[:100], rtol=1e-6, atol=1e-12)
    assert np.allclose(ode.y, ref.y, rtol=1e-5, atol=1e-7)
    # the interpolants: continuous at the steps, vectorised like SciPy's
    sol = OdeSolution(ts, dense)
    grid = np.linspace(0.0, t1, 257)
    assert sol(grid).shape == (2, 257)
    for k, d in enumerate(dense[:50]):
        assert np.allclose(d(ts[k + 1]), dense[k + 1](ts[k + 1]) if k + 1 < len(dense)
                           else ode.y, rtol=1e-12, atol=1e-12)


def test_a_non_finite_right_hand_side_halves_the_step() -> None:
    calls: list[float] = []

    def fun(t: float, y: FloatArray) -> FloatArray:
        calls.append(t)
        return np.full(1, np.nan) if t > 0.5 and len(calls) < 40 else -y

    ode, _, _ = integrate(fun, lambda t, y: -np.eye(1), np.ones(1), 1.0, rtol=1e-8,
                           atol=1e-10, first_step=0.3)
    assert ode.y[0] == pytest.approx(np.exp(-1.0), rel=1e-7)


def one_transition(dt: str = "5") -> TimedRun:
    return TimedRun((Visit(1, Fraction(0), frozenset(), WS.region(1).center),),
                    (Visit(8, Fraction(dt), frozenset(), WS.region(8).center),), Fraction(dt))


@pytest.mark.parametrize("feedforward", [False, True])
def test_the_paper_transition_agrees_with_scipy_radau(feedforward: bool) -> None:
    """The first 5 s transition of the paper's plan: the same verdicts, states within the
    tolerance, and the same step-size behaviour as SciPy's Radau (step counts within 5 %: with
    the paper's gains the error rides within 1e-7 of its funnel and rounding shifts a few
    rejections; with feedforward the very same steps)."""
    run, opts = one_transition(), ControllerOptions(feedforward=feedforward)
    ours = execute(run, WS, initial_state=paper_initial_state(), options=opts)
    ref = execute(run, WS, initial_state=paper_initial_state(), options=opts,
                  solver=SolverSettings(method="scipy-Radau"))
    assert ours.ok and ref.ok
    for a, b in zip(ours.summary["verdicts"], ref.summary["verdicts"], strict=True):
        assert a["name"] == b["name"] and a["holds"] == b["holds"]
    assert np.array_equal(ours.samples.t, ref.samples.t)
    scale = np.abs(ref.samples.x).max(axis=0) + 1e-3
    assert np.all(np.abs(ours.samples.x - ref.samples.x).max(axis=0) / scale < 1e-5)
    s_ours, s_ref = ours.summary["solver"], ref.summary["solver"]
    # SciPy's own counts spread over 583-599 steps when rtol moves by 1e-12 (relative)
    assert s_ours["steps"] == pytest.approx(s_ref["steps"], rel=0.05)
    assert s_ours["nfev"] == pytest.approx(s_ref["nfev"], rel=0.05)
    if feedforward:  # smooth: the very same steps, up to rounding
        assert (s_ours["steps"], s_ours["nfev"]) == (s_ref["steps"], s_ref["nfev"])
        assert np.allclose(ours.steps.t, ref.steps.t, rtol=1e-7, atol=1e-12)
        assert np.allclose(ours.samples.x, ref.samples.x, rtol=1e-8, atol=1e-9)
