"""`report.md` of an analysis run: the figures, with the paper's findings alongside."""

from __future__ import annotations

import numpy as np

from ..analysis.metrics import AGGREGATES, METRICS
from ..analysis.pipeline import DOMINANT_MOTION, METHODS, motion_at_springs
from ..model.parameters import COORDINATES, Parameters
from ..reference import NATURAL_FREQUENCIES_HZ, STEADY_AMPLITUDE
from .machine_life import foundation_section, springs_section, transient_section
from .process_markdown import process_section
from .units import DISPLAY_UNIT, SCALE, amplitude_text, below_tolerance
from .writing import image


def _fmt(v: float, digits: int = 4) -> str:
    return f"{v:.{digits}g}"


def _rel(value: float, reference: float) -> str:
    return f"relative difference {abs(value / reference - 1):.1e}" if reference > 0 else "reference zero"


def _ratio(a: float, b: float) -> str:
    return f"{a / b:.3g}" if b > 0 else "-"


def analysis_report(summary: dict, figures: dict[str, str]) -> str:
    s = summary
    p = s["parameters"]
    lines = [
        f"# vsopt analysis: {s['name']}",
        "",
        *(
            [
                "The interactive report: [report.html](report.html) (the machine in 3D, every mode animated, zoomable "
                "plots).",
                "",
            ]
            if "html" in figures
            else []
        ),
        f"Model: `{s['model']['kinematics']}` kinematics, `{s['model']['spring_frame']}` spring frame; "
        f"beta = {np.degrees(p['beta']):.2f} deg; drive m_d = {p['m_d']:g} kg, e = {p['e'] * 1e3:g} mm, "
        f"omega = {p['omega']:g} rad/s ({s['excitation']['frequency_hz']:.3f} Hz), "
        f"F = {s['excitation']['force_amplitude_N']:.1f} N. Config hash `{s['meta']['config_hash']}`.",
        "",
    ]
    if s["warnings"]:
        lines += ["## Warnings", ""] + [f"- {w}" for w in s["warnings"]] + [""]
    ref_f = s["reference_applies"]["frequencies"]
    lines += [
        "## Natural frequencies",
        "",
        f"By {METHODS['modal']}"
        + (
            " (the reference is the paper's, for its machine at beta = 0)."
            if ref_f
            else "; the paper's reference values are for its own machine, not this one, and are not shown."
        ),
        "",
        "| mode | undamped [Hz] |"
        + (" reference [Hz] |" if ref_f else "")
        + " damped [Hz] | damping ratio | dominant |",
        "|---|---|" + ("---|" if ref_f else "") + "---|---|---|",
    ]
    for i, m in enumerate(s["modes"]):
        ref = f" {NATURAL_FREQUENCIES_HZ[i]} |" if ref_f else ""
        lines.append(
            f"| {i + 1} | {m['frequency_hz']:.4f} |{ref} {m['damped_frequency_hz']:.4f} | "
            f"{m['damping_ratio']:.4f} | {', '.join(m['dominant'])} |"
        )
    rm = s["resonance_margin"]
    lines += [
        "",
        f"The drive at {s['excitation']['frequency_hz']:.3f} Hz lies {100 * rm['relative']:.1f} % from the nearest "
        f"natural frequency ({rm['nearest_mode_hz']:.3f} Hz).",
        "",
        *image(figures, "mode_shapes", "mode shapes"),
    ]
    if "free_peaks_vs_modal" in s:
        lines += [
            "## Free vibration (paper section 6.1, figures 8 and 9)",
            "",
            *image(figures, "free_time", "free vibration"),
            *image(figures, "free_spectrum", "free spectrum"),
            f"Spectrum: {s['spectrum_windows']['free']['record']}, {s['spectrum_windows']['free']['window']} window, "
            f"resolution {s['spectrum_windows']['free']['resolution_hz']:.4g} Hz.",
            "",
            "The damped frequencies of the modal analysis beside the spectral peaks (FFT; a peak is off by up to half "
            "a bin and by the decay's own line width) and beside a matrix-pencil fit of damped sinusoids to the decay "
            "itself (all coordinates at once). A mode shows only if the initial displacement excites it.",
            "",
            "| mode [Hz] | damped [Hz] | damping ratio | excited | FFT peak [Hz] | in | difference [Hz] "
            "| matrix pencil [Hz] | difference [Hz] | pencil damping ratio |",
            "|---|---|---|---|---|---|---|---|---|---|",
        ]
        for row in s["free_peaks_vs_modal"]:
            cells = [
                f"{row['mode_hz']:.3f}",
                f"{row['damped_hz']:.5f}",
                f"{row['damping_ratio']:.5f}",
                "yes" if row["excited"] else "no",
            ]
            cells += (
                [f"{row['peak_hz']:.3f}", row["coordinate"], f"{row['difference_hz']:+.3f}"]
                if "peak_hz" in row
                else ["-"] * 3
            )
            pencil = ("pencil_hz", ".5f"), ("pencil_difference_hz", "+.2e"), ("pencil_damping_ratio", ".5f")
            cells += [format(row[k], fmt) for k, fmt in pencil] if "pencil_hz" in row else ["-"] * 3
            lines.append("| " + " | ".join(cells) + " |")
        lines.append("")
    method = s["methods"]["steady_amplitude"]
    amp = s["steady_amplitude"]
    harm = s["steady_amplitude_harmonic"]
    simulated = method == "simulated"
    ref_a = s["reference_applies"]["amplitudes"]
    top = s["dominant_coordinates"][0] if s["dominant_coordinates"] else "y"
    if simulated:
        w = s["spectrum_windows"]["forced"]
        line = s["spectrum_drive_amplitude"]
        lines += [
            "## Forced vibration (paper section 6.2, figures 10 and 11)",
            "",
            *image(figures, "forced_time", "forced vibration"),
            *image(figures, "forced_spectrum", "forced spectrum"),
            f"Spectrum of the steady motion: {w['record']}, {w['window']} window, resolution {w['resolution_hz']:.4g} Hz. "
            + (
                f"Its line at the drive reads {top} = {_fmt(line[top] * SCALE, 7)} {DISPLAY_UNIT[top]} against the steady "
                f"amplitude {_fmt(amp[top] * SCALE, 7)} {DISPLAY_UNIT[top]} ({_rel(line[top], amp[top])})."
                if line[top] is not None
                else "The drive lies above the spectrum's highest frequency."
            ),
            "",
            "Steady amplitude (first harmonic) of each coordinate: the time simulation of the nonlinear model after the "
            "transient (least-squares fit over the steady window), and the harmonic solution of the linearized model:",
            "",
            "| coordinate | simulated | harmonic |" + (" reference |" if ref_a else ""),
            "|---|---|---|" + ("---|" if ref_a else ""),
        ]
    else:
        lines += [
            "## Steady forced response (harmonic solution)",
            "",
            f"The config has no `forced:` section, so nothing was simulated: the steady amplitudes and the sieve metrics "
            f"below are the {METHODS['harmonic']}.",
            "",
            "| coordinate | harmonic |" + (" reference |" if ref_a else ""),
            "|---|---|" + ("---|" if ref_a else ""),
        ]
    for c in COORDINATES:
        unit = DISPLAY_UNIT[c]
        floor = s["simulation"]["abstol"]
        cells = ([amplitude_text(amp[c], c, floor)] if simulated else []) + [f"{_fmt(harm[c] * SCALE)} {unit}"]
        if ref_a:
            cells.append(" ".join(STEADY_AMPLITUDE[c]) if c in STEADY_AMPLITUDE else "-")
        lines.append(f"| {c} | " + " | ".join(cells) + " |")
    if simulated and any(abs(amp[c]) < s["simulation"]["abstol"] for c in COORDINATES):
        lines += ["", below_tolerance(s["simulation"])]
    if not ref_a:
        lines += ["", "The paper's reference amplitudes are for its own machine and drive, not this one: not shown."]
    params = Parameters.from_mapping(p)
    size = motion_at_springs(amp, params)
    order = sorted(size, key=size.get, reverse=True)
    largest, second = order[0], order[1]
    length = max(p["y1"], p["z1"])
    verdict = "as the paper finds" if largest == "y" else "not y, as the paper finds for its machine"
    lines += [
        "",
        f"Paper: *considerable forced oscillations are available only by GC y*. Here ({method}) the largest motion is "
        f"{largest}, {verdict}; next is {second}, whose motion at the spring attachments (rotations times "
        f"max(y1, z1) = {length:g} m) is {_ratio(size[second], size[largest])} of it. Coordinates moving at least "
        f"{100 * DOMINANT_MOTION:.0f} % of the largest: {', '.join(s['dominant_coordinates'])}.",
        "",
        "## Sifting surface",
        "",
        *image(figures, "sieve_trajectories", "sieve trajectories"),
    ]
    g = s["sieve"]
    lines += [
        f"From the {METHODS[s['methods']['sieve']]}:",
        "",
        "| metric | value |",
        "|---|---|",
        *(f"| {METRICS[k].label} | {METRICS[k].text(g[k], METRICS[k].table_fmt)} |" for k in AGGREGATES),
        "",
        "Paper: *the trajectory of the sifting surface is steady and rectilinear*. Here the largest ellipticity is "
        f"{g['ellipticity_max']:.3g}: "
        + (
            "below 0.1, so the paths are nearly straight lines. "
            if g["ellipticity_max"] < 0.1
            else "above 0.1, so the paths are visibly elliptic, not rectilinear. "
        )
        + "The frame's rotations (a translation moves every point alike) make the along amplitude vary by "
        f"{100 * g['along_spread']:.3g} % across the surface and turn the paths by up to "
        f"{METRICS['direction_error_max'].text(g['direction_error_max'], '.3g')} from the excitation direction.",
        "",
        "## Frequency response",
        "",
        f"The steady amplitude over a band of drive frequencies, by the {METHODS['harmonic']}.",
        "",
        *image(figures, "frequency_response", "frequency response"),
    ]
    lines += foundation_section(s)
    lines += transient_section(s, figures)
    lines += springs_section(s)
    if "process" in s:
        lines += process_section(s["process"], figures)
    return "\n".join(lines)
