"""Report sections of the machine's whole life: foundation forces, transients, spring stress (Markdown)."""

from __future__ import annotations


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
        lines += ["", f"Cross-check, {cc['method']}: resultant {cc['resultant_N']:.3f} N, "
                  f"relative difference {cc['resultant_rel_diff']:.2g}."]
    lines.append("")
    return lines
