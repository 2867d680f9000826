"""The report section on the material (issue 13), from summary.json's ``process`` entry."""

from __future__ import annotations

import numpy as np

from ..analysis.material.deck import KV_ONE_PERIOD
from .writing import image


def _v(x, scale=1e3, digits=4):
    return "-" if x is None else f"{x * scale:.{digits}g}"


def process_section(p: dict, figures: dict[str, str]) -> list[str]:
    d = p["deck"]
    tv = p["transport_velocity"]
    kv = p["throw_index"]
    counts = ", ".join(f"{n} {k}" for k, n in p["regime_counts"].items())
    cc = p["throw_solution_vs_simulation"]
    lines = [
        "## What the material does",
        "",
        f"Deck inclined {d['inclination_deg']:.2f} deg (gravity {', '.join(f'{g:.4g}' for g in d['gravity'])} m/s^2 in "
        f"frame coordinates), friction {d['friction']:g}, restitution {d['restitution']:g}. Steady motion: "
        f"{p['motion']}. Transport by the {p['method']['transport']}; cross-check by the {p['method']['cross_check']}.",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| stroke of the mass centre (peak-to-peak along the excitation) | {p['stroke'] * 1e3:.4f} mm |",
        f"| machine factor K = A omega^2 / g | {p['machine_factor']:.4f} |",
        f"| throw index Kv over the surface | {kv['min']:.4f} to {kv['max']:.4f} |",
        f"| regime | {p['regime']} ({counts}) |",
        f"| mean transport velocity | {_v(tv['mean'])} mm/s"
        + ("" if tv["direction_deg"] is None else f", {tv['direction_deg']:.2f} deg from +y towards +z")
        + " |",
        f"| transport speed over the surface | {_v(tv['min'])} to {_v(tv['max'])} mm/s |",
        f"| transport spread (max - min) / mean | {_spread(tv)} |",
        f"| every point's particle periodic | {'yes' if p['all_periodic'] else 'no'} |",
        "",
    ]
    if kv["min"] <= 1.0 < kv["max"]:
        lines += [
            f"The throw is uneven: the frame's rocking gives Kv from {kv['min']:.3f} to {kv['max']:.3f}, so part of "
            "the surface lifts off and part does not.",
            "",
        ]
    elif kv["min"] > 1.0:
        lines += [
            f"Every point throws, but unevenly: Kv varies by {100 * (kv['max'] - kv['min']) / kv['min']:.1f} % over "
            "the "
            f"surface (the rocking), and with it the flight and the transport speed ({_v(tv['min'])} to "
            f"{_v(tv['max'])} mm/s).",
            "",
        ]
    if cc["points"]:
        lines += [
            f"Method (a) vs (b) at the {cc['points']} throwing points: flight fraction within "
            f"{cc['flight_fraction_max_abs_diff']:.2e}, transport within {100 * cc['transport_max_rel_diff']:.2f} % "
            "(relative). Method (a) assumes the particle rides with the deck while in contact; (b) lets it slide "
            "with Coulomb friction (it must, just before lift-off, where the normal force vanishes), so the two "
            "agree where friction is ample and at Kv = sqrt(1 + pi^2).",
            "",
        ]
    lines += [
        *image(figures, "particle_paths", "particle paths"),
        *image(figures, "transport_surface", "transport over the surface"),
        *image(figures, "regime_map", "regime map"),
        f"Regimes: resting (Kv <= 1, friction carries the material), sliding (Kv <= 1, the deck's tangential "
        f"acceleration beats friction), throw (1 < Kv <= {KV_ONE_PERIOD:.3f}, flights shorter than a period), "
        "long flight (beyond: flights of more than one period, where screens run rough).",
        "",
        "Per point (method b; phases of the normal motion):",
        "",
        "| y [mm] | z [mm] | stroke [mm] | K | Kv | regime | lift-off [deg] | flight [T] | v [mm/s] | direction [deg] "
        "| (a) flight [T] | (a) v [mm/s] |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for q in p["per_point"]:
        a = q.get("throw_solution")
        lo = "-" if q["lift_off_phase"] is None else f"{np.degrees(q['lift_off_phase']):.2f}"
        dr = "-" if q["transport_direction_deg"] is None else f"{q['transport_direction_deg']:.2f}"
        av = "-" if a is None else f"{np.linalg.norm(a['transport_velocity']) * 1e3:.3f}"
        af = "-" if a is None else f"{a['flight_fraction']:.4f}"
        lines.append(
            f"| {q['point'][1] * 1e3:.0f} | {q['point'][2] * 1e3:.0f} | {q['stroke'] * 1e3:.4f} | "
            f"{q['machine_factor']:.4f} | {q['throw_index']:.4f} | {q['regime']} | {lo} | {q['flight_fraction']:.4f} | "
            f"{q['transport_speed'] * 1e3:.3f} | "
            f"{dr} | {af} | {av} |"
        )
    lines += ["", *_bed_section(p)]
    return lines


def _bed_section(p: dict) -> list[str]:
    cases = p.get("bed_loads", []) + ([p["bed"]] if "bed" in p else [])
    if not cases:
        return []
    lines = [
        "### The material's load on the machine",
        "",
        "The bed, shared equally by the sieve points, acts on the frame through its first-harmonic contact force: "
        "an added mass where it rides with the deck, added mass and damping where it throws (method a) or "
        "slides (method b); steady motion and bed state iterated to a fixed point on the harmonic path.",
        "",
        "| bed [kg] | of M | natural frequencies [Hz] | y amplitude [mm] | along mean [mm] | Kv | regime "
        "| transport [mm/s] | spread | bed force | converged |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for c in cases:
        fr = "-" if c["fraction_of_M"] is None else f"{c['fraction_of_M']:.2f}"
        tv = c["transport_velocity"]
        sp = "-" if tv["spread"] is None else f"{tv['spread']:.4f}"
        how = ", ".join(f"{n} {k}" for k, n in c["bed_force_method"].items()) or "-"
        lines.append(
            f"| {c['bed_mass']:.3f} | {fr} | {', '.join(f'{f:.3f}' for f in c['natural_frequencies_hz'])} | "
            f"{c['steady_amplitude']['y'] * 1e3:.4f} | {c['along_mean'] * 1e3:.4f} | "
            f"{c['throw_index']['min']:.3f} to {c['throw_index']['max']:.3f} | {c['regime']} | "
            f"{tv['mean'] * 1e3:.3f} | {sp} | "
            f"{how} | {'yes' if c['converged'] else 'NO (' + str(c['iterations']) + ' iterations)'} |"
        )
    lines.append("")
    return lines


def _spread(tv: dict) -> str:
    return "- (no transport)" if tv["spread"] is None else f"{tv['spread']:.4f}"
