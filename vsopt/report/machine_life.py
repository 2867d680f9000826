"""Report sections of the machine's whole life: foundation forces, transients, spring stress (Markdown)."""

from __future__ import annotations

from .units import amplitude_text, below_tolerance
from .writing import image


def foundation_section(s: dict) -> list[str]:
    """Forces on the foundation and isolation, from summary["foundation"]."""
    fd = s.get("foundation")
    if fd is None:
        return []
    fa = fd["force_amplitude_N"]
    lines = [
        "## Forces on the foundation and isolation",
        "",
        f"At the operating point ({fd['method']} solution): the springs and the coupling pass a resultant of "
        f"{fa['resultant']:.2f} N to the foundation (amplitudes x {fa['x']:.3g}, y {fa['y']:.3g}, z {fa['z']:.3g} N) "
        f"for an exciting force of {fd['exciting_force_N']:.1f} N: transmissibility {fd['transmissibility']:.4f}.",
        "",
        "| support | elastic x, y, z [N] | damping x, y, z [N] | resultant [N] | deflection x, y, z [mm] |",
        "|---|---|---|---|---|",
    ]
    for name, row in fd["per_support"].items():
        el = ", ".join(f"{row['elastic_N'][a]:.3g}" for a in "xyz")
        dm = ", ".join(f"{row['damping_N'][a]:.3g}" for a in "xyz")
        dl = ", ".join(f"{row['deflection_m'][a] * 1e3:.3g}" for a in "xyz")
        lines.append(f"| {name} | {el} | {dm} | {row['resultant_N']:.3g} | {dl} |")
    iso = fd["isolation_ratio"]
    lines += [""]
    if iso:
        low = fd["isolation_ratio_min"]
        verdict = "meets" if low >= fd["isolation_target"] else "falls short of"
        lines.append(
            "Isolation ratio (operating frequency / natural frequency below it): "
            + ", ".join(f"mode {k}: {v:.3f}" for k, v in iso.items())
            + f". The smallest, {low:.2f}, {verdict} the practice of {fd['isolation_target']:g} or more."
        )
    else:
        lines.append("No natural frequency lies below the operating frequency: the suspension does not isolate.")
    cc = fd.get("cross_check")
    if cc is not None and cc["resultant_rel_diff"] is not None:
        lines += [
            "",
            f"Cross-check, {cc['method']}: resultant {cc['resultant_N']:.3f} N, "
            f"relative difference {cc['resultant_rel_diff']:.2g}.",
        ]
    lines.append("")
    return lines


def transient_section(s: dict, figures: dict) -> list[str]:
    """Peaks of a transient against the steady operating values, from summary["transient"]."""
    tr = s.get("transient")
    if tr is None:
        return []
    sp = tr["speed_rad_s"]
    lines = [
        "## Transient: the passage through resonance",
        "",
        f"Profile `{tr['profile']}` over {tr['duration_s']:g} s ({tr['method']}); shaft speed from "
        f"{sp['start']:.2f} to {sp['end']:.2f} rad/s (max {sp['max']:.2f}).",
        "",
    ]
    lines += image(figures, "transient", "transient")
    lines += ["| quantity | peak | multiple of steady |", "|---|---|---|"]
    floor = s["simulation"]["abstol"]
    for c, v in tr["peak_amplitude"].items():
        ratio = tr["peak_ratio"][c]
        lines.append(f"| {c} | {amplitude_text(v, c, floor)} | {'-' if ratio is None else f'{ratio:.3f}'} |")
    lines.append(
        f"| sieve point travel | {tr['peak_sieve_travel_m'] * 1e3:.4g} mm | {tr['peak_sieve_travel_ratio']:.3f} |"
    )
    for name, v in tr["peak_deflection_m"].items():
        lines.append(f"| {name} deflection | {v * 1e3:.4g} mm | {tr['peak_deflection_ratio'][name]:.3f} |")
    lines.append(
        f"| force on the foundation | {tr['peak_foundation_force_N']:.4g} N | {tr['peak_foundation_force_ratio']:.3f} |"
    )
    if any(abs(v) < floor for v in tr["peak_amplitude"].values()):
        lines += ["", below_tolerance(s["simulation"])]
    near = [row for row in tr["time_near_natural_frequencies"] if row["time_s"] > 0]
    lines += [
        "",
        "Time within "
        + f"{100 * tr['time_near_natural_frequencies'][0]['band']:g} % of a natural frequency: "
        + (", ".join(f"{row['frequency_hz']:.2f} Hz {row['time_s']:.3f} s" for row in near) if near else "none")
        + ".",
    ]
    mo = tr.get("motor")
    if mo is not None:
        br = ", ".join(
            f"{b['speed_rad_s']:.2f} rad/s ({'stable' if b['stable'] else 'unstable'})" for b in mo["branches"]
        )
        lines += [
            "",
            f"Motor `{mo['kind']}`: steady speeds from the energy balance L = H + S ({mo['method']}): "
            f"{br or 'none in the range'}; the run ends at {mo['final_speed_rad_s']:.2f} rad/s.",
        ]
        if mo["captured_at_resonance"]:
            lines.append(
                f"**The drive is captured at the {mo['captured_near_hz']:.2f} Hz resonance (Sommerfeld effect)**: "
                "a stable speed above it exists, but the motor cannot pass the resonance."
            )
        else:
            lines.append("The drive is not captured at a resonance.")
    lines.append("")
    return lines


def springs_section(s: dict) -> list[str]:
    """Leaf-spring stiffness check, stress and fatigue, from summary["springs"]."""
    sp = s.get("springs")
    if sp is None:
        return []
    lines = [
        "## Leaf springs: stiffness, stress and fatigue",
        "",
        "| stiffness | configured [N/m] | beam [N/m] | difference | |",
        "|---|---|---|---|---|",
    ]
    for k, c in sp["stiffness_check"].items():
        verdict = "agrees" if c["agrees"] else "**disagrees**"
        lines.append(
            f"| {k} | {c['configured_N_m']:.6g} | {c['beam_N_m']:.6g} | {100 * c['relative_difference']:.2f} % | {verdict} |"
        )
    lines += [
        "",
        f"Bending stress amplitude at the operating point {sp['stress_amplitude_Pa'] / 1e6:.2f} MPa "
        f"(mean {sp['mean_stress_Pa'] / 1e6:.2f} MPa): Goodman safety factor {sp['goodman_safety_factor']:.2f} ({sp['method']}).",
    ]
    if "peak_stress_transient_Pa" in sp:
        lines.append(
            f"Peak over the transient {sp['peak_stress_transient_Pa'] / 1e6:.2f} MPa "
            f"({sp['peak_stress_ratio']:.2f} x the operating amplitude); static safety at that peak "
            f"{sp['static_safety_at_transient_peak']:.2f}."
        )
    lines.append("")
    return lines
