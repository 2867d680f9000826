"""Time-domain simulation with CasADi's own integrators (cvodes, idas, rk, collocation)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np

from ..cache import batched, cached_function, compiled_batch
from ..config.schema import Simulation, default
from ..errors import SimulationError
from ..model.parameters import COORDINATES, Parameters
from ..model.separator import NQ, NX, SeparatorModel
from .tables import timeseries_columns, timeseries_frame

PLUGINS = ("cvodes", "idas", "rk", "collocation")


@dataclass(frozen=True)
class IntegratorSettings:
    """Numerical settings of a simulation (SI); the defaults are the config's ``simulation:`` section's."""

    plugin: str = default(Simulation, "integrator")
    abstol: float = default(Simulation, "abstol")
    reltol: float = default(Simulation, "reltol")
    max_num_steps: int = default(Simulation, "max_num_steps")
    steps_per_sample: int = 4  # fixed-step plugins (rk, collocation) only
    max_angle: float = default(Simulation, "max_angle")  # rad; beyond this the orbit is reported as diverged
    multistep: str = default(Simulation, "multistep")  # cvodes: Adams suits this lightly damped, non-stiff oscillator

    def options(self) -> dict:
        if self.plugin not in PLUGINS:
            raise ValueError(f"unknown integrator {self.plugin!r}; expected one of {PLUGINS}")
        if self.plugin in ("cvodes", "idas"):
            opts = {"abstol": self.abstol, "reltol": self.reltol, "max_num_steps": self.max_num_steps}
            if self.plugin == "cvodes":
                opts["linear_multistep_method"] = self.multistep
            return opts
        opts = {"number_of_finite_elements": self.steps_per_sample}
        if self.plugin == "collocation":
            opts.update({"interpolation_order": 3, "collocation_scheme": "radau"})
        return opts


@dataclass(frozen=True)
class TimeSeries:
    """Sampled motion: t (n,), q, dq, ddq (n, 6), SI."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray

    def last(self, duration: float) -> TimeSeries:
        """The samples of the final ``duration`` seconds."""
        keep = self.t >= self.t[-1] - duration - 1e-12
        return TimeSeries(self.t[keep], self.q[keep], self.dq[keep], self.ddq[keep])

    def to_dataframe(self):
        """The samples as a pandas DataFrame indexed by ``t [s]``, columns ``y [m]``, ``dy [m/s]``,
        ``ddy [m/s^2]`` ... (needs pandas: vsopt[dataframe])."""
        return timeseries_frame(self)

    def table(self) -> tuple[list[str], np.ndarray]:
        """(header with units, one row per sample): ``t [s]``, then q, dq, ddq (SI), as in the CSV."""
        return ["t [s]", *timeseries_columns()], np.column_stack([self.t, self.q, self.dq, self.ddq])

    def arrays(self, prefix: str) -> dict[str, np.ndarray]:
        return {f"{prefix}_t": self.t, f"{prefix}_q": self.q, f"{prefix}_dq": self.dq, f"{prefix}_ddq": self.ddq}


#: The names cvodes asks its DAE for (CasADi's SundialsInterface: ``oracle.factory("daeF", ...)`` and
#: ``("jacF", ...)``), with their inputs and outputs, colons as underscores. A compiled library that holds
#: Functions of these names serves them directly (``External::factory``); without them CasADi wraps the
#: compiled DAE in an MX Function, whose per-call overhead was 15-19 % of a 10 s forced run's CPU time.
CVODES_ENTRIES = {
    "daeF": (("t", "x", "z", "p", "u"), ("ode", "alg")),
    "jacF": (("t", "x", "z", "p", "u"), ("jac_ode_x", "jac_alg_x", "jac_ode_z", "jac_alg_z")),
}


def cvodes_entries(dae: ca.Function) -> tuple[ca.Function, ca.Function]:
    """cvodes' ``daeF`` and ``jacF`` (see :data:`CVODES_ENTRIES`) of the SX ``dae`` (inputs t, x, z, p, u;
    outputs ode, alg, quad, zero; no algebraic states). The Jacobian is ``dae.jacobian()``'s ``jac_ode_x``,
    the expression CasADi differentiates when it builds ``jacF`` itself: the same operations, so a run on
    these entries takes the same steps to the last bit."""
    names_in, (ode_name, alg_name) = CVODES_ENTRIES["daeF"]
    args = [ca.SX.sym(n, dae.sparsity_in(i)) for i, n in enumerate(dae.name_in())]
    out = dae(*args)
    nx = dae.size1_in("x")
    daef = ca.Function("daeF", args, [out[0], ca.SX(0, 1)], names_in, (ode_name, alg_name))
    jac = dae.jacobian()
    jacobian = jac(*args, *out)[jac.index_out("jac_ode_x")]
    jacf = ca.Function(
        "jacF", args, [jacobian, ca.SX(0, nx), ca.SX(nx, 0), ca.SX(0, 0)], names_in, CVODES_ENTRIES["jacF"][1]
    )
    return daef, jacf


def cvodes_dae(name: str, t: ca.SX, x: ca.SX, p: ca.SX, ode: ca.SX, extra=()):
    """The DAE Function of dx/dt = ``ode``(t, x, p) for ``ca.integrator(..., "cvodes", ...)``: compiled and
    cached (:func:`vsopt.cache.cached_function`) with cvodes' entry points (:func:`cvodes_entries`) and the
    ``extra`` Functions in one library; interpreted where nothing compiles. Returns (Function, Lookup)."""
    none = ca.SX(0, 1)
    dae = ca.Function(name, [t, x, none, p, none], [ode, none, none, none], ca.dyn_in(), ca.dyn_out())
    return cached_function(dae, extra=(*cvodes_entries(dae), *extra))


def integrate(F: ca.Function, x0: np.ndarray, p: np.ndarray, stats: dict | None = None) -> np.ndarray:
    """The states (n, nx) of the integrator ``F`` (``xf``, nx x n, dense) from ``x0`` with parameters ``p``,
    written by CasADi straight into a numpy array (a FunctionBuffer: no CasADi matrix, no conversion, which
    took 8-10 ms of a 42 ms forced run for 10,000 samples). ``stats``: a dict to update with the run's
    statistics (steps, right-hand side calls ...). Raises RuntimeError with CasADi's message on failure."""
    i_x0, i_p, i_xf = F.index_in("x0"), F.index_in("p"), F.index_out("xf")
    sp = F.sparsity_out(i_xf)
    if not sp.is_dense():
        raise ValueError(f"{F.name()}: xf is not dense")
    x0 = np.ascontiguousarray(x0, dtype=float).ravel()
    p = np.ascontiguousarray(p, dtype=float).ravel()
    if x0.size != F.nnz_in(i_x0) or p.size != F.nnz_in(i_p):
        raise ValueError(f"{F.name()} takes x0 ({F.nnz_in(i_x0)},) and p ({F.nnz_in(i_p)},), got {x0.shape}, {p.shape}")
    out = np.empty((sp.size2(), sp.size1()))  # column-major nx x n: the rows of a C-ordered (n, nx) array
    buffer, evaluate = F.buffer()  # one per call: its own memory, nothing shared between callers
    buffer.set_arg(i_x0, memoryview(x0))
    buffer.set_arg(i_p, memoryview(p))
    buffer.set_res(i_xf, memoryview(out))
    evaluate()
    if buffer.ret() != 0:
        raise RuntimeError(f"{F.name()} failed (return value {buffer.ret()})")
    if stats is not None:
        stats.update(buffer.stats())
    return out


def _time_grid(duration: float, step: float) -> np.ndarray:
    n = int(round(duration / step))
    if n < 2 or abs(n * step - duration) > 1e-9 * duration:
        raise ValueError(f"duration {duration} s must be a whole number (>= 2) of output steps {step} s")
    return np.linspace(0.0, duration, n + 1)


class Simulator:
    """Builds CasADi integrators for one model and reuses them across calls.

    The output grid is fixed when an integrator is built, so one is kept per
    (grid, settings); the parameters are an input, never baked in.
    """

    def __init__(self, model: SeparatorModel, settings: IntegratorSettings | None = None):
        self.model = model
        self.settings = settings or IntegratorSettings()
        self._build = lru_cache(maxsize=8)(self._make_integrator)
        self._rhs = lru_cache(maxsize=8)(self.model.ode.map)
        self._compiled = None  # (DAE Function, accelerations batch or None, method), on first use

    def _compiled_parts(self):
        """The right-hand side as a DAE Function for cvodes (compiled with cvodes' own entry points where a
        compiler works, :func:`cvodes_dae`), the accelerations' compiled batch (or None) and how the RHS is
        evaluated."""
        if self._compiled is None:
            x, t = ca.SX.sym("x", NX), ca.SX.sym("t")
            p = ca.SX.sym("p", self.model.ode.size1_in(2))
            # one row [x, t, p] per sample: the samples' accelerations in one C loop from numpy
            row = ca.SX.sym("row", NX + 1 + p.numel())
            rows = batched(
                ca.Function("separator_rhs_rows", [row], [ca.densify(self.model.ode(row[:NX], row[NX], row[NX + 1 :]))])
            )
            dae, lookup = cvodes_dae("separator_dae", t, x, p, ca.cse(self.model.ode(x, t, p)), extra=(rows,))
            self._compiled = (dae, compiled_batch(lookup, rows), lookup.method())
        return self._compiled

    @property
    def dae(self) -> ca.Function:
        """The DAE Function cvodes integrates (compiled where it can be, see :func:`cvodes_dae`)."""
        return self._compiled_parts()[0]

    @property
    def rhs_method(self) -> str:
        """What evaluates the right-hand side inside cvodes."""
        return self._compiled_parts()[2] if self.settings.plugin == "cvodes" else "CasADi virtual machine"

    def _make_integrator(self, duration: float, step: float) -> ca.Function:
        grid = _time_grid(duration, step)
        name = f"sim_{self.settings.plugin}"
        if self.settings.plugin == "cvodes":  # the other plugins keep the symbolic DAE (they build on it)
            return ca.integrator(name, "cvodes", self.dae, 0.0, list(grid[1:]), self.settings.options())
        x = ca.SX.sym("x", NX)
        t = ca.SX.sym("t")
        p = ca.SX.sym("p", self.model.ode.size1_in(2))
        dae = {"x": x, "t": t, "p": p, "ode": ca.cse(self.model.ode(x, t, p))}
        return ca.integrator(name, self.settings.plugin, dae, 0.0, list(grid[1:]), self.settings.options())

    def integrator(self, duration: float, step: float) -> ca.Function:
        """The (cached) integrator for this grid: F(x0, p) -> xf (12 x n)."""
        return self._build(float(duration), float(step))

    def run(self, params: Parameters, duration: float, step: float, x0=None, accelerations: bool = True) -> TimeSeries:
        """Simulate from ``x0`` (12,; default rest) for ``duration`` s, sampled every ``step`` s.

        Accelerations are the model's right-hand side at the samples (exact, not
        differenced); ``accelerations=False`` skips them (ddq is then NaN).
        """
        x0 = np.zeros(NX) if x0 is None else np.asarray(x0, dtype=float).ravel()
        self._check_start(x0)
        F = self.integrator(duration, step)
        try:
            xf = integrate(F, x0, params.vector())
        except RuntimeError as exc:
            last = str(exc).strip().splitlines()[-1] if str(exc).strip() else "unknown error"
            hint = ""
            if "TOO_MUCH_WORK" in last:
                hint = f" (max_num_steps = {self.settings.max_num_steps} was reached: raise simulation.max_num_steps)"
            raise SimulationError(f"the {self.settings.plugin} integration failed: {last}{hint}") from None
        X = np.vstack([x0, xf])
        t = _time_grid(duration, step)
        self._check(t, X)
        if accelerations:
            ddq = self._accelerations(X, t, params.vector())
        else:
            ddq = np.full((len(t), NQ), np.nan)
        return TimeSeries(t=t, q=X[:, :NQ], dq=X[:, NQ:], ddq=ddq)

    def _accelerations(self, X: np.ndarray, t: np.ndarray, p: np.ndarray) -> np.ndarray:
        """ddq (n, 6) at the samples: the model's right-hand side, compiled in bulk where it can be."""
        batch = self._compiled_parts()[1]
        if batch is not None:
            return batch(np.hstack([X, t[:, None], np.broadcast_to(p, (len(t), p.size))]))[:, NQ:]
        return np.array(self._rhs(X.shape[0])(X.T, t[None, :], p)).T[:, NQ:]

    def _check_start(self, x0: np.ndarray) -> None:
        """An initial angle beyond max_angle is bad input, not a divergence."""
        angles = np.abs(x0[3:NQ])
        if angles.max() > self.settings.max_angle:
            j = int(np.argmax(angles))
            raise SimulationError(
                f"initial condition beyond max_angle: {COORDINATES[3 + j]} = {angles[j]:.4g} rad "
                f"({np.degrees(angles[j]):.3g} deg) at t = 0 exceeds simulation.max_angle = "
                f"{self.settings.max_angle:.4g} rad ({np.degrees(self.settings.max_angle):.3g} deg); "
                "start within it, or raise max_angle"
            )

    def _check(self, t: np.ndarray, X: np.ndarray) -> None:
        bad = ~np.isfinite(X).all(axis=1)
        if bad.any():
            raise SimulationError(f"the integration diverged: non-finite state at t = {t[np.argmax(bad)]:.4g} s")
        angles = np.abs(X[:, 3:6])
        over = angles.max(axis=1) > self.settings.max_angle
        if over.any():
            k = int(np.argmax(over))
            j = int(np.argmax(angles[k]))
            raise SimulationError(
                f"the motion diverged: {COORDINATES[3 + j]} reached {angles[k, j]:.3g} rad at t = {t[k]:.4g} s, beyond "
                f"max_angle = {self.settings.max_angle} rad (the model holds for small oscillations)"
            )
