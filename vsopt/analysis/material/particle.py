"""Method (b): an event-driven simulation of one particle on the deck's periodic motion.

The deck point moves as d(t) = a cos(omega t) + b sin(omega t) (frame coordinates; normal x,
tangential y, z: :mod:`.deck`). The particle is in one of three states:

* **flight**: under gravity alone. Its height over the deck after a start at t_0 with relative
  normal velocity hd_0 and normal contact force N_0 (per unit mass, at t_0) is, exactly,

      h(s) = hd_0 s - N_0 s^2 / 2 + A_n [cos(tau_0) p(omega s) - sin(tau_0) q(omega s)],

  p = theta - sin theta, q = theta^2/2 - 1 + cos theta (series for small theta), tau_0 the normal
  phase at t_0: well conditioned right after a lift-off, where h vanishes to third order. The
  landing is its first root (bracketed by sampling, then Brent's method to rounding);
* **stick**: moving with the deck while friction can carry it, |a_t - g_t| <= mu N; the onset of
  slip is a root of that margin (bracketed, Brent);
* **slide**: Coulomb friction mu N against the relative velocity w (2-D, in the deck's plane),
  w' = g_t - a_t(t) - mu N(t) w / |w|, integrated by DOP853 (rtol 1e-12) until w stops
  (|w| reaches ``STOP_SPEED``: then stick, or slide on in the new direction) or lift-off.

Lift-off, where N = g_n + a_n(t) falls through 0, is found in closed form (N is a sinusoid).
Impact: Newton's restitution e on the normal relative velocity, a Coulomb impulse (at most mu
times the normal impulse) on the tangential one; with e = 0 (plastic) the particle stays on the
deck. The simulation starts at rest at the deck's lowest point and runs period by period until the
period's transport, flight time and state repeat (relative change below ``periodic_tol``); the
transport velocity is the particle's advance over the averaged periods divided by their time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .deck import Deck, PointMotion

#: Relative sliding speed (m/s) at which a slide counts as stopped. The position error it
#: causes is of order STOP_SPEED^2 / (mu g) (1e-23 m), far below everything reported.
STOP_SPEED = 1e-11

#: Relative sliding speed (m/s) below which a slide starting from rest is in its stiff layer.
STIFF_SPEED = 1e-5

#: Outgoing relative normal speed, as a fraction of A_n omega, below which a bounce ends in
#: contact (ends the infinite sequence of ever smaller bounces with restitution > 0).
REST_SPEED = 1e-9

#: Segments of one simulation at most (a guard against an endless stick-slip toggle).
MAX_SEGMENTS = 200000

_GL = np.polynomial.legendre.leggauss(8)


def _time_in(segments, kind: str, ta: float, tb: float) -> float:
    """The time within [ta, tb] the segments of ``kind`` ("flight", "slide", "stick") take."""
    return sum(max(0.0, min(sg.t1, tb) - max(sg.t0, ta)) for sg in segments if sg.kind == kind)


def _p(th):
    th = np.asarray(th, dtype=float)
    t2 = th * th
    series = th * t2 * (1 / 6 - t2 / 120 + t2**2 / 5040 - t2**3 / 362880 + t2**4 / 39916800)
    return np.where(np.abs(th) < 0.1, series, th - np.sin(th))


def _q(th):
    th = np.asarray(th, dtype=float)
    t2 = th * th
    series = t2 * t2 * (1 / 24 - t2 / 720 + t2**2 / 40320 - t2**3 / 3628800 + t2**4 / 479001600)
    return np.where(np.abs(th) < 0.1, series, t2 / 2 - 1 + np.cos(th))


@dataclass
class _Segment:
    """One piece of the motion: relative tangential displacement s(t) (2,) and relative velocity w(t) (3,)."""

    t0: float
    t1: float
    kind: str  # "flight", "stick", "slide"
    rel: object  # callable t -> (s (2,), w (3,))


@dataclass(frozen=True)
class ParticleResult:
    """Method (b) at one point: the particle's periodic regime (or its average, if it has none)."""

    transport: np.ndarray  # (2,) mean velocity along the deck (y, z), m/s
    flight_fraction: float  # time in flight per period / period
    lift_off_phase: float | None  # normal phase tau of the period's first lift-off, rad (None: no flight)
    periodic: bool
    periods: int  # periods simulated
    relative_velocity_harmonic: np.ndarray  # (3,) complex first harmonic of v_particle - v_deck
    path_t: np.ndarray = field(repr=False)  # one period's times (averaging window's last period)
    path_particle: np.ndarray = field(repr=False)  # (n, 3) particle position (its start on the deck point)
    path_deck: np.ndarray = field(repr=False)  # (n, 3) deck point position
    slide_fraction: float = (
        0.0  # time sliding over the deck per period / period (the slip the throw solution (a) neglects)
    )

    @property
    def speed(self) -> float:
        return float(np.linalg.norm(self.transport))


class ParticleSimulation:
    """The event-driven simulation of one particle on the periodic motion of one deck point."""

    def __init__(
        self,
        motion: PointMotion,
        deck: Deck,
        max_periods: int = 200,
        average_periods: int = 1,
        periodic_tol: float = 1e-11,
    ):
        self.m = motion
        self.deck = deck
        self.w = motion.omega
        self.T = 2 * np.pi / motion.omega
        self.An = motion.normal_amplitude
        self.phi = motion.normal_phase
        self.kv = self.An * self.w**2 / deck.g_normal
        self.mu = deck.friction
        self.e = deck.restitution
        self.gn = deck.g_normal
        self.gt = deck.g_tangential
        self.max_periods = max_periods
        self.average_periods = average_periods
        self.tol = periodic_tol
        self.scale = float(np.linalg.norm(motion.a) + np.linalg.norm(motion.b)) + np.linalg.norm(self.gt) / self.w**2
        # tangential motion u_t(t) = a_t cos(wt) + b_t sin(wt)
        self.at, self.bt = np.asarray(motion.a[1:], float), np.asarray(motion.b[1:], float)
        self._a, self._b = tuple(map(float, motion.a)), tuple(map(float, motion.b))
        self._gt = tuple(map(float, self.gt))

    # -- the deck --------------------------------------------------------------------------
    def u_t(self, t):
        return self.at * np.cos(self.w * t) + self.bt * np.sin(self.w * t)

    def v_t(self, t):
        return self.w * (-self.at * np.sin(self.w * t) + self.bt * np.cos(self.w * t))

    def acc_t(self, t):
        return -(self.w**2) * self.u_t(t)

    def tau(self, t):
        return self.w * t + self.phi

    def normal_force(self, t):
        """N / m = g_n + a_n(t) (>= 0 in contact)."""
        return self.gn - self.An * self.w**2 * np.sin(self.tau(t))

    def stick_margin(self, t):
        return self.mu * self.normal_force(t) - np.linalg.norm(self.acc_t(t) - self.gt)

    def next_lift_off(self, t):
        """First time > t (or = t) where N falls through zero; inf if Kv <= 1."""
        if self.kv <= 1.0:
            return np.inf
        tau0 = np.arcsin(1.0 / self.kv)
        k = np.ceil((self.tau(t) - tau0) / (2 * np.pi) - 1e-12)
        return (tau0 + 2 * np.pi * k - self.phi) / self.w

    # -- the phases ------------------------------------------------------------------------
    def _first_crossing(self, f, t, t_end, first_steps=()):
        """First t' in (t, t_end] with f(t') < 0 (f(t) >= 0 assumed): bracket by sampling, then Brent.

        The search runs in the offset s = t' - t, so that its resolution does not degrade with t.
        """

        def g(s):
            return f(t + s)

        span = t_end - t
        n = max(2, int(np.ceil(span / (self.T / 128))))
        grid = sorted(set([s for s in first_steps if s < span] + list(np.linspace(0.0, span, n + 1)[1:])))
        lo = 0.0
        for s in grid:
            if g(s) < 0:
                from scipy.optimize import brentq  # scipy on first use: an optimization without a deck never pays it

                return t + brentq(g, lo, s, xtol=1e-17 * self.T, rtol=1e-15, maxiter=300)
            lo = s
        return None

    def _flight(self, t0, Pt0, Vt0, hd0):
        """Flight from t0; returns (landing time, segment)."""
        tau0 = self.tau(t0)
        N0 = self.normal_force(t0)
        c0, s0 = np.cos(tau0), np.sin(tau0)
        w, An, gt = self.w, self.An, self.gt

        def h(t):
            s = t - t0
            th = w * s
            return hd0 * s - N0 * s * s / 2 + An * (c0 * _p(th) - s0 * _q(th))

        def rel(t):
            s = t - t0
            pos = Pt0 + Vt0 * s + 0.5 * gt * s * s - self.u_t(t)
            vt = Vt0 + gt * s - self.v_t(t)
            th = w * s
            vn = hd0 - N0 * s + An * w * (c0 * (1 - np.cos(th)) - s0 * (th - np.sin(th)))
            return pos, np.concatenate([[vn], vt])

        steps = [self.T * 10.0**k for k in range(-9, -2)]
        for horizon in (1, 4, 16, 64):
            t1 = self._first_crossing(h, t0, t0 + horizon * self.T, steps)
            if t1 is not None:
                return t1, _Segment(t0, t1, "flight", rel)
        raise RuntimeError(f"no landing within 64 periods of a lift-off (Kv = {self.kv:.6g})")

    def _stick(self, t0, s0, t_end):
        """Stick from t0 until slip onset or t_end; returns (end time, slipped, segment)."""
        rel = _const_rel(s0)
        if self.stick_margin(t0) < 0:
            return t0, True, None
        t1 = self._first_crossing(self.stick_margin, t0, t_end)
        if t1 is None:
            return t_end, False, _Segment(t0, t_end, "stick", rel)
        return t1, True, _Segment(t0, t1, "stick", rel)

    def _slide(self, t0, w0, s0, t_end):
        """Slide from t0 with relative velocity w0 until it stops or t_end; returns (end time, w, s, stopped, segment).

        Wherever |w| is tiny the slide is stiff: the friction's direction w / |w| turns on the time
        scale |w| / (mu N). A slide from rest crosses that layer in closed form (:meth:`_layer`); a
        2-D slide whose speed passes near zero without stopping is handed to Radau (implicit, exact
        Jacobian, rtol 1e-6: at most 2e-11 m/s absolute there) while |w| < ``STIFF_SPEED`` (back to
        DOP853 at rtol 1e-12 above twice that).
        """
        w0 = np.asarray(w0, float)
        if np.linalg.norm(w0) < 2 * STOP_SPEED:
            d = self.gt - self.acc_t(t0)
            w0 = 2 * STOP_SPEED * d / max(np.linalg.norm(d), 1e-300)
        y = np.concatenate([w0, s0])
        pieces = []
        t = t0
        if np.linalg.norm(w0) < STIFF_SPEED and t0 < t_end:
            jump = self._layer(t0, s0, t_end)
            if jump is not None:
                t, y = jump
                pieces.append(_Layer(t0, t, s0, y))
        stopped = False
        while t < t_end:
            # hysteresis: Radau hands over at 2 STIFF_SPEED, DOP853 at STIFF_SPEED; 1.5 lies between
            stiff = np.hypot(y[0], y[1]) < 1.5 * STIFF_SPEED
            sol = self._integrate(t, t_end, y, "Radau" if stiff else "DOP853")
            if float(sol.t[-1]) <= t and not (sol.status == 1 and sol.t_events[0].size):
                raise RuntimeError(f"a slide made no progress at t = {t:.17g} s (|w| = {np.hypot(y[0], y[1]):.3g} m/s)")
            pieces.append(sol)
            t, y = float(sol.t[-1]), sol.y[:, -1]
            if sol.status == 1 and sol.t_events[0].size:
                stopped = True
                break
            if sol.status == 0:
                break
        return self._slide_end(t0, pieces, t, stopped)

    def _layer(self, t0, s0, t_end):
        """Cross the stiff layer of a slide from rest in closed form; (t, y) where |w| = STIFF_SPEED, or None.

        While |w| is small its direction follows a_rel = g_t - a_t (the friction turns it there on
        the time scale |w| / (mu N)), so w(t) = integral of (|a_rel| - mu N) a_rel / |a_rel| from t0,
        by Gauss-Legendre quadrature. The neglected lag of the direction changes w by about
        |w|^2 |d(direction)/dt| / |a_rel| times the layer's length, below 1e-12 m/s here.
        """
        xi, wts = _GL

        def drive(t):
            c, sn = math.cos(self.w * t), math.sin(self.w * t)
            w2 = self.w * self.w
            ar = np.array(
                [
                    self._gt[0] + w2 * (self._a[1] * c + self._b[1] * sn),
                    self._gt[1] + w2 * (self._a[2] * c + self._b[2] * sn),
                ]
            )
            N = max(self.gn - w2 * (self._a[0] * c + self._b[0] * sn), 0.0)
            size = math.hypot(ar[0], ar[1])
            return ar - self.mu * N * ar / size if size > 0 else ar

        def w_at(d):
            ts = t0 + d * (1 + xi) / 2
            return (d / 2) * sum(wt * drive(tt) for wt, tt in zip(wts, ts))

        def excess(d):
            return np.linalg.norm(w_at(d)) - STIFF_SPEED

        cap = min(t_end - t0, self.T / 50)
        if cap <= 0 or excess(cap) <= 0:
            return None
        from scipy.optimize import brentq

        d = brentq(excess, 0.0, cap, xtol=1e-16 * self.T, rtol=1e-14)
        ts = t0 + d * (1 + xi) / 2
        # s(t0 + d) = s0 + integral of w; w at the nodes by the same quadrature on sub-intervals
        s1 = np.asarray(s0, float) + (d / 2) * sum(wt * w_at(tt - t0) for wt, tt in zip(wts, ts))
        return t0 + d, np.concatenate([w_at(d), s1])

    def _rhs(self, t, y):
        # plain float arithmetic: this is called tens of thousands of times per point
        c, sn = math.cos(self.w * t), math.sin(self.w * t)
        w2 = self.w * self.w
        ay = -w2 * (self._a[1] * c + self._b[1] * sn)
        az = -w2 * (self._a[2] * c + self._b[2] * sn)
        N = self.gn + w2 * (self._a[0] * c + self._b[0] * sn) * -1.0
        f = self.mu * (max(0.0, N)) / math.hypot(y[0], y[1])
        return np.array([self._gt[0] - ay - f * y[0], self._gt[1] - az - f * y[1], y[0], y[1]])

    def _jac(self, t, y):
        wv = y[:2]
        speed = np.hypot(wv[0], wv[1])
        u = wv / speed
        J = np.zeros((4, 4))
        J[:2, :2] = -self.mu * max(self.normal_force(t), 0.0) * (np.eye(2) - np.outer(u, u)) / speed
        J[2:, :2] = np.eye(2)
        return J

    def _integrate(self, t0, t_end, y0, method):
        """One piece of a slide; terminal events: the stop, and leaving (Radau) or entering (DOP853) the stiff band."""

        def stop(t, y):
            return np.hypot(y[0], y[1]) - STOP_SPEED

        stop.terminal, stop.direction = True, -1
        if method == "Radau":

            def band(t, y):
                return np.hypot(y[0], y[1]) - 2 * STIFF_SPEED

            band.terminal, band.direction = True, 1
            extra = {"jac": self._jac, "rtol": 1e-6}  # |w| < 2 STIFF_SPEED: 2e-11 m/s absolute
        else:

            def band(t, y):
                return np.hypot(y[0], y[1]) - STIFF_SPEED

            band.terminal, band.direction = True, -1
            extra = {"rtol": 1e-12}
        from scipy.integrate import solve_ivp

        sol = solve_ivp(
            self._rhs,
            (t0, t_end),
            y0,
            method=method,
            atol=[1e-14, 1e-14, 1e-17, 1e-17],
            events=[stop, band],
            dense_output=True,
            **extra,
        )
        if sol.status < 0:
            raise RuntimeError(f"the slide integration failed: {sol.message}")
        return sol

    def _slide_end(self, t0, pieces, t1, stopped):
        spans = [(float(p.t[0]), float(p.t[-1]), p.sol) for p in pieces]
        if spans and spans[-1][1] < t1:
            raise ValueError("slide pieces end before the slide")

        def rel(t):
            for a, b, dense in spans:
                if t <= b or (a, b, dense) is spans[-1]:
                    y = dense(t)
                    return y[2:], np.array([0.0, y[0], y[1]])
            raise ValueError(t)

        y1 = spans[-1][2](t1) if spans else None
        return t1, y1[:2], y1[2:], stopped, _Segment(t0, t1, "slide", rel)

    # -- the whole run ---------------------------------------------------------------------
    def run(self) -> ParticleResult:
        # start at rest at the deck's lowest point (tau = -pi/2: largest normal force)
        t = (-np.pi / 2 - self.phi) / self.w
        t_start = t
        bounds = [t_start + k * self.T for k in range(self.max_periods + 1)]
        t_stop = bounds[-1]
        segments: list[_Segment] = []
        lift_offs: list[float] = []
        mode, s_rel, w_rel = "stick", np.zeros(2), np.zeros(2)
        hd_start = 0.0  # the normal relative speed a flight starts with (set with every "flight_start")
        per_period: list[tuple] = []
        checked = 0
        window = None
        while t < t_stop and len(segments) < MAX_SEGMENTS:
            if mode == "flight_start":
                Pt0 = self.u_t(t) + s_rel
                Vt0 = self.v_t(t) + w_rel
                t1, seg = self._flight(t, Pt0, Vt0, hd_start)
                segments.append(seg)
                lift_offs.append(t)
                t = t1
                s_rel, wv = seg.rel(t1)
                vn_minus, wt_minus = wv[0], wv[1:]
                vn_plus = -self.e * vn_minus
                impulse = (1 + self.e) * max(-vn_minus, 0.0)
                speed = np.linalg.norm(wt_minus)
                w_rel = np.zeros(2) if speed <= self.mu * impulse else wt_minus * (1 - self.mu * impulse / speed)
                if vn_plus > REST_SPEED * self.An * self.w:
                    mode, hd_start = "flight_start", vn_plus
                elif self.normal_force(t) < 0:
                    mode, hd_start = "flight_start", 0.0
                else:
                    mode = "slide" if np.linalg.norm(w_rel) > 0 else "stick"
            else:
                # a contact phase ends at the next period boundary at the latest, so that the periodic
                # regime is noticed as soon as it is reached
                boundary = bounds[min(checked + 1, len(bounds) - 1)]
                lift = self.next_lift_off(t)
                t_lo = min(lift, boundary if boundary > t else t_stop)
                if mode == "stick":
                    t1, slipped, seg = self._stick(t, s_rel, t_lo)
                    if seg is not None:
                        segments.append(seg)
                    t = t1
                    w_rel = np.zeros(2)
                    mode = "slide" if slipped and t < t_lo else "stick"
                else:
                    t1, w_rel, s_rel, stopped, seg = self._slide(t, w_rel, s_rel, t_lo)
                    segments.append(seg)
                    t = t1
                    if stopped:
                        w_rel = np.zeros(2)
                        mode = "stick"
                if t >= t_lo and t_lo == lift and lift < t_stop:
                    mode, hd_start = "flight_start", 0.0
            # per-period bookkeeping at every completed period boundary
            while checked + 1 < len(bounds) and bounds[checked + 1] <= t:
                per_period.append(self._period_stats(segments, bounds[checked], bounds[checked + 1]))
                checked += 1
                if window is None:
                    window = self._periodic_window(per_period)
                if window is not None and checked >= window[1]:
                    break
            if window is not None and checked >= window[1]:
                break
        periodic = window is not None and window[1] <= len(per_period)
        if not periodic:
            n = len(per_period)
            window = (max(n // 2, n - 50), n) if n > 8 else (0, n)
        k0, k1 = window
        ta, tb = bounds[k0], bounds[k1]
        s_a = _rel_at(segments, ta)[0]
        s_b = _rel_at(segments, tb)[0]
        transport = (s_b - s_a) / (tb - ta)
        flight = float(np.mean([per_period[k][1] for k in range(k0, k1)]))
        last_lo = [x for x in lift_offs if bounds[k1 - 1] <= x < bounds[k1]]
        lift_phase = float(np.mod(self.tau(last_lo[0]), 2 * np.pi)) if last_lo else None
        W = _first_harmonic(segments, ta, tb, self.w)
        pt, pp, pd = self._path(segments, bounds[k1 - 1], bounds[k1])
        slide = _time_in(segments, "slide", ta, tb) / (tb - ta)
        return ParticleResult(
            transport=transport,
            flight_fraction=flight,
            lift_off_phase=lift_phase,
            periodic=periodic,
            periods=checked,
            relative_velocity_harmonic=W,
            path_t=pt,
            path_particle=pp,
            path_deck=pd,
            slide_fraction=float(slide),
        )

    def _period_stats(self, segments, ta, tb):
        s_a, w_a = _rel_at(segments, ta)
        s_b, w_b = _rel_at(segments, tb)
        flight = _time_in(segments, "flight", ta, tb) / self.T
        return (s_b - s_a, flight, w_b)

    def _periodic_window(self, per_period):
        """(first, end) periods to average once two consecutive periods repeat, else None."""
        if len(per_period) < 3:
            return None
        (d1, f1, w1), (d2, f2, w2) = per_period[-2], per_period[-1]
        vel = self.An * self.w + np.linalg.norm(self.v_t(0.0)) + np.linalg.norm(self.gt) / self.w
        same = (
            np.linalg.norm(d2 - d1) <= self.tol * self.scale
            and abs(f2 - f1) <= self.tol
            and np.linalg.norm(w2 - w1) <= self.tol * vel
        )
        if not same:
            return None
        k = len(per_period)
        return (k, k + self.average_periods)

    def _path(self, segments, ta, tb, n=241):
        """One period of the particle's and the deck's positions (the particle's advance included)."""
        t = np.linspace(ta, tb, n)
        deck = self.m.displacement(t)
        part = deck.copy()
        s_a = _rel_at(segments, ta)[0]
        for i, ti in enumerate(t):
            sg = _segment_at(segments, ti)
            part[i, 1:] += sg.rel(ti)[0] - s_a
            if sg.kind == "flight":
                part[i, 0] += self._height(sg, ti)
        return t - ta, part, deck

    def _height(self, sg, t):
        # integrate the relative normal velocity of the flight (exact: its antiderivative is h)
        xi, wts = _GL
        half = (t - sg.t0) / 2
        ts = sg.t0 + half * (1 + xi)
        return float(half * sum(wt * sg.rel(tt)[1][0] for wt, tt in zip(wts, ts)))


class _Layer:
    """The stiff layer crossed in closed form: w and s interpolated (|w| < STIFF_SPEED there)."""

    def __init__(self, t0, t1, s0, y1):
        self.t = np.array([t0, t1])
        self.status = 0
        self._s0, self._y1 = np.asarray(s0, float), np.asarray(y1, float)

    def sol(self, t):
        # w grows from 0 about quadratically (linearly after a reversal): an O(STIFF_SPEED) interpolation
        r = (t - self.t[0]) / (self.t[1] - self.t[0])
        return np.concatenate([self._y1[:2] * r * r, self._s0 + (self._y1[2:] - self._s0) * r**3])


def _const_rel(s0):
    s0 = np.array(s0, float)
    return lambda t: (s0, np.zeros(3))


def _segment_at(segments, t):
    for sg in reversed(segments):
        if sg.t0 <= t <= sg.t1:
            return sg
    raise ValueError(f"no segment holds t = {t}")


def _rel_at(segments, t):
    return _segment_at(segments, t).rel(t)


def _first_harmonic(segments, ta, tb, omega):
    """(2 / (tb - ta)) * integral of w(t) exp(-i omega t) over [ta, tb] (w = 0 while stuck)."""
    xi, wts = _GL
    total = np.zeros(3, complex)
    piece = (2 * np.pi / omega) / 32
    for sg in segments:
        a, b = max(sg.t0, ta), min(sg.t1, tb)
        if b <= a or sg.kind == "stick":
            continue
        n = int(np.ceil((b - a) / piece))
        edges = np.linspace(a, b, n + 1)
        for lo, hi in zip(edges[:-1], edges[1:]):
            half = (hi - lo) / 2
            for x, wt in zip(xi, wts):
                tt = lo + half * (1 + x)
                total += wt * half * sg.rel(tt)[1] * np.exp(-1j * omega * tt)
    return 2 * total / (tb - ta)


def simulate_particle(motion: PointMotion, deck: Deck, settings=None) -> ParticleResult:
    """Method (b) at one point; ``settings`` a :class:`vsopt.config.schema.ParticleSimulation` (or None)."""
    kw = (
        {}
        if settings is None
        else dict(
            max_periods=settings.max_periods,
            average_periods=settings.average_periods,
            periodic_tol=settings.periodic_tol,
        )
    )
    return ParticleSimulation(motion, deck, **kw).run()
