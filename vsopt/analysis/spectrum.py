"""Single-sided amplitude spectra, peak detection, harmonic fits and damped-mode estimates of sampled signals."""

from __future__ import annotations

import numpy as np

#: Windows :func:`amplitude_spectrum` applies. "rectangular" reads a line on a bin exactly;
#: "flat-top" (scipy's five-term window, D'Antona & Ferrero) reads any line within its
#: scalloping ripple of 0.01 dB (1.2e-3), wherever it falls between bins.
#:
#: The window and the peak search are numpy here, not scipy.signal: importing scipy.signal loads
#: scipy.stats and most of scipy (over a second), for a cosine sum and a scan of local maxima. Tests
#: compare both with scipy.signal.
WINDOWS = ("rectangular", "flat-top")

#: Relative amplitude error bound of the flat-top window (0.01 dB ripple).
FLAT_TOP_RIPPLE = 10 ** (0.01 / 20) - 1


def amplitude_spectrum(t: np.ndarray, signal: np.ndarray, window: str = "rectangular") -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum (as the paper's figures 9 and 11).

    A sinusoid of amplitude A at a bin frequency shows as a peak of height A
    (the window's coherent gain is divided out). ``signal`` may be (n,) or (n, k);
    returns (f (m,), P1 (m,) or (m, k)).
    """
    if window not in WINDOWS:
        raise ValueError(f"unknown window {window!r}; expected one of {WINDOWS}")
    t = np.asarray(t)
    x = np.asarray(signal, dtype=float)
    dt = float(np.mean(np.diff(t)))
    n = len(t)
    w = np.ones(n) if window == "rectangular" else flat_top_window(n)
    w = w.reshape((n,) + (1,) * (x.ndim - 1))
    Y = np.fft.rfft(x * w, axis=0) / np.sum(w)
    P1 = np.abs(Y)
    P1[1 : (n + 1) // 2] *= 2  # the Nyquist bin (n even) is not doubled
    return np.fft.rfftfreq(n, dt), P1


#: Coefficients of the flat-top window (scipy.signal.windows.flattop; D'Antona & Ferrero, 2006, p. 48).
FLAT_TOP = (0.21557895, 0.41663158, 0.277263158, 0.083578947, 0.006947368)


def flat_top_window(n: int) -> np.ndarray:
    """The periodic flat-top window of ``n`` samples (as ``scipy.signal.windows.flattop(n, sym=False)``)."""
    if n <= 1:
        return np.ones(n)
    fac = np.linspace(-np.pi, np.pi, n + 1)[:-1]  # periodic: the symmetric window of n + 1, its last sample dropped
    w = np.zeros(n)
    for k, a in enumerate(FLAT_TOP):
        w += a * np.cos(k * fac)
    return w


def local_maxima(x: np.ndarray) -> np.ndarray:
    """Indices of the local maxima of ``x`` (as scipy.signal.find_peaks): a sample above its left
    neighbour and, after any run of equal samples, above the next different one; a flat top is
    reported at its middle (rounded down). The end samples are never maxima."""
    x = np.asarray(x, dtype=float)
    if x.size < 3:
        return np.zeros(0, dtype=np.intp)
    change = np.flatnonzero(np.diff(x) != 0) + 1  # the first sample of each run of equal values
    starts = np.concatenate(([0], change))
    ends = np.concatenate((change, [x.size])) - 1  # the last sample of each run
    v = x[starts]
    inner = np.arange(1, starts.size - 1)
    top = inner[(v[inner] > v[inner - 1]) & (v[inner] > v[inner + 1])]
    return (starts[top] + ends[top]) // 2


def prominent_peaks(x: np.ndarray, min_prominence: float) -> np.ndarray:
    """Indices of the local maxima of ``x`` of prominence at least ``min_prominence``, ascending
    (as ``scipy.signal.find_peaks(x, prominence=min_prominence)[0]``).

    The prominence of a peak is its height above the higher of the two lowest points between it and
    the nearest higher sample on either side (or the end of the record).
    """
    x = np.asarray(x, dtype=float)
    keep = []
    candidates = local_maxima(x)
    if candidates.size:  # no peak rises more than min_prominence above the lowest sample: most of a noise floor
        candidates = candidates[x[candidates] - x.min() >= min_prominence]
    for k in candidates:
        higher_left = np.flatnonzero(x[:k] > x[k])
        higher_right = np.flatnonzero(x[k + 1 :] > x[k])
        lo = higher_left[-1] + 1 if higher_left.size else 0
        hi = k + 1 + higher_right[0] if higher_right.size else x.size
        base = max(x[lo : k + 1].min(), x[k:hi].min())
        if x[k] - base >= min_prominence:
            keep.append(k)
    return np.asarray(keep, dtype=np.intp)


def find_peaks(
    f: np.ndarray, P: np.ndarray, rel_prominence: float = 0.01, max_peaks: int = 8
) -> list[tuple[float, float]]:
    """Peaks of one spectrum whose prominence is at least ``rel_prominence`` of its maximum (DC excluded).

    A ripple on the skirt of a larger peak is high but not prominent, so it is not
    a peak. Frequencies are refined by parabolic interpolation of the log amplitude;
    returns [(frequency, amplitude)] of the ``max_peaks`` highest, sorted by frequency.
    """
    P = np.asarray(P, dtype=float)
    if P.size < 3 or not np.any(P[1:] > 0):
        return []
    top = P[1:].max()
    idx = prominent_peaks(P[1:], rel_prominence * top)
    peaks = []
    df = f[1] - f[0]
    for k in idx + 1:
        if k >= len(P) - 1:
            continue
        a, b, c = np.log(np.maximum(P[k - 1 : k + 2], 1e-300))
        denom = a - 2 * b + c
        shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
        peaks.append((float(f[k] + shift * df), float(P[k])))
    peaks.sort(key=lambda fa: -fa[1])
    return sorted(peaks[:max_peaks])


def hermite_resample(t: np.ndarray, y: np.ndarray, dy: np.ndarray, ddy: np.ndarray, t_new: np.ndarray) -> np.ndarray:
    """Quintic Hermite interpolation of samples with their first and second derivatives.

    Exact for polynomials of degree 5; for a sinusoid of angular frequency w on a step h
    the error is at most (w h / 2)^6 / 720 of its amplitude. ``y``, ``dy``, ``ddy`` are (n, k).
    """
    t = np.asarray(t, dtype=float)
    i = np.clip(np.searchsorted(t, t_new, side="right") - 1, 0, len(t) - 2)
    h = (t[i + 1] - t[i])[:, None]
    s = ((t_new - t[i]) / (t[i + 1] - t[i]))[:, None]
    s3, s4, s5 = s**3, s**4, s**5
    return (
        (1 - 10 * s3 + 15 * s4 - 6 * s5) * y[i]
        + (s - 6 * s3 + 8 * s4 - 3 * s5) * h * dy[i]
        + 0.5 * (s**2 - 3 * s3 + 3 * s4 - s5) * h**2 * ddy[i]
        + (10 * s3 - 15 * s4 + 6 * s5) * y[i + 1]
        + (-4 * s3 + 7 * s4 - 3 * s5) * h * dy[i + 1]
        + 0.5 * (s3 - 2 * s4 + s5) * h**2 * ddy[i + 1]
    )


def matrix_pencil(signals: np.ndarray, dt: float, rel_tol: float = 1e-5) -> tuple[np.ndarray, np.ndarray]:
    """Damped modes of a free decay: signals[n, c] = sum_i Re(h_ci exp(s_i n dt)), estimated by the matrix pencil.

    One set of poles s_i serves every column (the modes are common to all coordinates):
    the Hankel matrices of the columns are stacked, the signal subspace is the right
    singular vectors above ``rel_tol`` of the largest singular value, and the poles are the
    eigenvalues of the shift-invariance pencil (Hua & Sarkar 1990). Exact, up to rounding,
    for a noise-free sum of damped sinusoids.

    Returns (damped frequency [Hz], damping ratio), one entry per oscillating pole pair,
    ascending in frequency.
    """
    Y = np.asarray(signals, dtype=float)
    Y = Y.reshape(len(Y), -1)
    n = Y.shape[0]
    L = n // 3  # pencil parameter in [n/3, n/2]: least noise sensitivity (Hua & Sarkar)
    if L < 2:
        raise ValueError(f"a matrix-pencil fit needs at least 6 samples, got {n}")
    H = np.vstack([np.lib.stride_tricks.sliding_window_view(Y[:, c], L + 1) for c in range(Y.shape[1])])
    _, sv, Vh = np.linalg.svd(H, full_matrices=False)
    order = int(np.sum(sv > rel_tol * sv[0])) if sv[0] > 0 else 0
    if order == 0:
        return np.zeros(0), np.zeros(0)
    V = Vh[:order].T
    z = np.linalg.eigvals(np.linalg.pinv(V[:-1]) @ V[1:]).astype(complex)
    z = z[np.abs(z) > 0]
    s = np.log(z) / dt
    s = s[s.imag > 0]  # one of each conjugate pair; real poles do not oscillate
    s = s[np.argsort(s.imag)]
    return s.imag / (2 * np.pi), -s.real / np.abs(s)


def harmonic_fit(t: np.ndarray, signal: np.ndarray, omega: float, harmonics: int = 3) -> dict[str, np.ndarray]:
    """Least-squares fit signal ~ c0 + sum_h a_h cos(h w t) + b_h sin(h w t).

    Exact for a periodic signal with these harmonics whatever the window length.
    Returns c0 (k,), a and b (harmonics, k) for a signal (n, k).
    """
    t = np.asarray(t)
    cols = [np.ones_like(t)]
    for h in range(1, harmonics + 1):
        cols += [np.cos(h * omega * t), np.sin(h * omega * t)]
    basis = np.column_stack(cols)
    coef, *_ = np.linalg.lstsq(basis, np.asarray(signal, dtype=float).reshape(len(t), -1), rcond=None)
    return {"c0": coef[0], "a": coef[1::2], "b": coef[2::2]}
