"""`report.md` of an analysis run: the figures, with the paper's findings alongside."""

from __future__ import annotations

import numpy as np

from ..model.parameters import COORDINATES
from ..reference import NATURAL_FREQUENCIES_HZ, STEADY_AMPLITUDE
from .process_markdown import process_section
from .units import DISPLAY_UNIT, SCALE


def _fmt(v: float, digits: int = 4) -> str:
    return f"{v:.{digits}g}"


def analysis_report(summary: dict, figures: dict[str, str]) -> str:
    s = summary
    p = s["parameters"]
    lines = [
        f"# vsopt analysis: {s['name']}",
        "",
        f"Model: `{s['model']['kinematics']}` kinematics, `{s['model']['spring_frame']}` spring frame; "
        f"beta = {np.degrees(p['beta']):.2f} deg; drive m_d = {p['m_d']:g} kg, e = {p['e'] * 1e3:g} mm, "
        f"omega = {p['omega']:g} rad/s ({s['excitation']['frequency_hz']:.3f} Hz), "
        f"F = {s['excitation']['force_amplitude_N']:.1f} N. Config hash `{s['meta']['config_hash']}`.",
        "",
        "## Natural frequencies",
        "",
        "| mode | undamped [Hz] | reference [Hz] | damped [Hz] | damping ratio | dominant |",
        "|---|---|---|---|---|---|",
    ]
    beta0 = abs(p["beta"]) < 1e-12
    for i, m in enumerate(s["modes"]):
        ref = NATURAL_FREQUENCIES_HZ[i] if beta0 else "-"
        lines.append(
            f"| {i + 1} | {m['frequency_hz']:.4f} | {ref} | {m['damped_frequency_hz']:.4f} | "
            f"{m['damping_ratio']:.4f} | {', '.join(m['dominant'])} |"
        )
    rm = s["resonance_margin"]
    lines += [
        "",
        f"The drive at {s['excitation']['frequency_hz']:.3f} Hz lies {100 * rm['relative']:.1f} % from the nearest "
        f"natural frequency ({rm['nearest_mode_hz']:.3f} Hz).",
        "",
        f"![mode shapes]({figures['mode_shapes']})",
        "",
    ]
    if "free_peaks_vs_modal" in s:
        lines += [
            "## Free vibration (paper section 6.1, figures 8 and 9)",
            "",
            f"![free vibration]({figures['free_time']})",
            "",
            f"![free spectrum]({figures['free_spectrum']})",
            "",
            "Spectral peaks beside the modal analysis (a mode shows only if the initial displacement excites it):",
            "",
            "| mode [Hz] | damped [Hz] | excited | spectrum peak [Hz] | in | difference [Hz] |",
            "|---|---|---|---|---|---|",
        ]
        for row in s["free_peaks_vs_modal"]:
            if "peak_hz" in row:
                lines.append(
                    f"| {row['mode_hz']:.3f} | {row['damped_hz']:.3f} | yes | {row['peak_hz']:.3f} | "
                    f"{row['coordinate']} | {row['difference_hz']:+.3f} |"
                )
            else:
                lines.append(f"| {row['mode_hz']:.3f} | {row['damped_hz']:.3f} | {'yes' if row['excited'] else 'no'} | - | - | - |")
        lines.append("")
    lines += ["## Forced vibration (paper section 6.2, figures 10 and 11)", ""]
    if "forced_time" in figures:
        lines += [f"![forced vibration]({figures['forced_time']})", "", f"![forced spectrum]({figures['forced_spectrum']})", ""]
    amp = s["steady_amplitude"]
    harm = s["steady_amplitude_harmonic"]
    lines += [
        "Steady amplitude (first harmonic) of each coordinate: time simulation of the nonlinear model after the "
        "transient, and the harmonic solution of the linearized model:",
        "",
        "| coordinate | simulation | harmonic | reference |",
        "|---|---|---|---|",
    ]
    for c in COORDINATES:
        unit = DISPLAY_UNIT[c]
        ref = " ".join(STEADY_AMPLITUDE[c]) if (c in STEADY_AMPLITUDE and beta0) else "-"
        lines.append(f"| {c} | {_fmt(amp[c] * SCALE)} {unit} | {_fmt(harm[c] * SCALE)} {unit} | {ref} |")
    # rotations as the displacement they cause at the spring attachment (z1 away from O1)
    as_length = {c: amp[c] * (1.0 if c in ("x", "y", "z") else p["z1"]) for c in COORDINATES}
    top = max(as_length, key=as_length.get)
    second = max((c for c in COORDINATES if c != top), key=as_length.get)
    lines += [
        "",
        f"Paper: *considerable forced oscillations are available only by GC y*. Here the largest motion is "
        f"{top}; next is {second}, whose motion at the spring attachments (rotations times z1) is "
        f"{as_length[second] / as_length[top]:.3g} of it.",
        "",
        "## Sifting surface",
        "",
        f"![sieve trajectories]({figures['sieve_trajectories']})",
        "",
    ]
    g = s["sieve"]
    lines += [
        "| metric | value |",
        "|---|---|",
        f"| mean amplitude along the excitation | {g['along_mean'] * 1e3:.4f} mm |",
        f"| spread of the along amplitude (max-min)/mean | {g['along_spread']:.4f} |",
        f"| largest transverse / along ratio | {g['transverse_ratio_max']:.4f} |",
        f"| largest ellipticity (minor/major) | {g['ellipticity_max']:.4f} |",
        f"| largest direction error | {g['direction_error_max_deg']:.3f} deg |",
        "",
        "Paper: *the trajectory of the sifting surface is steady and rectilinear*. The ellipticity stays "
        f"{'below 0.1, so the paths are nearly straight lines' if g['ellipticity_max'] < 0.1 else 'above 0.1: the paths are visibly elliptic'}, and "
        f"the rotations of the frame make the along amplitude vary by {100 * g['along_spread']:.0f} % across the "
        f"surface and tilt the paths by up to {g['direction_error_max_deg']:.1f} deg, which is what the optimizer addresses.",
        "",
        "## Frequency response",
        "",
        f"![frequency response]({figures['frequency_response']})",
        "",
    ]
    if "process" in s:
        lines += process_section(s["process"], figures)
    return "\n".join(lines)
