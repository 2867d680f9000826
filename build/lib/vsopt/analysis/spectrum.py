"""Single-sided amplitude spectra, peak detection and harmonic fits of sampled signals."""

from __future__ import annotations

import numpy as np


def amplitude_spectrum(t: np.ndarray, signal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum (as the paper's figures 9 and 11).

    A sinusoid of amplitude A at a bin frequency shows as a peak of height A.
    ``signal`` may be (n,) or (n, k); returns (f (m,), P1 (m,) or (m, k)).
    """
    t = np.asarray(t)
    dt = float(np.mean(np.diff(t)))
    n = len(t)
    Y = np.fft.rfft(signal, axis=0) / n
    P1 = np.abs(Y)
    P1[1 : (n + 1) // 2] *= 2  # the Nyquist bin (n even) is not doubled
    return np.fft.rfftfreq(n, dt), P1


def find_peaks(f: np.ndarray, P: np.ndarray, rel_height: float = 0.01, max_peaks: int = 8) -> list[tuple[float, float]]:
    """Local maxima of one spectrum above ``rel_height`` of its maximum (DC excluded).

    Peak frequencies are refined by parabolic interpolation of the log amplitude;
    returns [(frequency, amplitude)] sorted by frequency.
    """
    P = np.asarray(P, dtype=float)
    if P.size < 3 or not np.any(P[1:] > 0):
        return []
    top = P[1:].max()
    peaks = []
    for k in range(2, len(P) - 1):
        if P[k] > P[k - 1] and P[k] >= P[k + 1] and P[k] >= rel_height * top:
            a, b, c = np.log(np.maximum(P[k - 1 : k + 2], 1e-300))
            denom = a - 2 * b + c
            shift = 0.5 * (a - c) / denom if denom != 0 else 0.0
            df = f[1] - f[0]
            peaks.append((float(f[k] + shift * df), float(P[k])))
    peaks.sort(key=lambda fa: -fa[1])
    return sorted(peaks[:max_peaks])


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
