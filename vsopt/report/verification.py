"""Sections of an optimization's report that check the NLP against a second method: the leaf springs' stress and
the material. Each is written once, as a :class:`Section` of plain sentences and a table built from the
optimization's summary.json content; :func:`section_markdown` renders it for report.md and the page's template
(``section.html.j2``) for report.html, so both say the same.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Section", "material_section", "section_markdown", "stress_section", "verification_sections"]


@dataclass(frozen=True)
class Section:
    """A report section: paragraphs, an optional bold verdict, a table, and paragraphs after it (plain text)."""

    heading: str
    intro: tuple[str, ...] = ()
    verdict: str = ""
    header: tuple[str, ...] = ()
    rows: tuple[tuple[str, ...], ...] = ()
    notes: tuple[str, ...] = ()


def section_markdown(section: Section | None) -> list[str]:
    """report.md's lines of ``section`` (none for None)."""
    if section is None:
        return []
    lines = [f"## {section.heading}", ""]
    for p in section.intro:
        lines += [p, ""]
    if section.verdict:
        lines += [f"**{section.verdict}**", ""]
    if section.header:
        lines += ["| " + " | ".join(section.header) + " |", "|" + "---|" * len(section.header)]
        lines += ["| " + " | ".join(row) + " |" for row in section.rows]
        lines.append("")
    for p in section.notes:
        lines += [p, ""]
    return lines


def _cell(v, scale: float = 1.0, fmt: str = ".3f") -> str:
    return "-" if v is None else f"{v * scale:{fmt}}"


#: Pa -> MPa, as the analysis report shows a leaf's stress (vsopt.report.machine_life).
MPA = 1e-6


def stress_section(s: dict) -> Section | None:
    """The NLP's largest leaf stress amplitude at the optimum beside the analysis of the exported design, each with
    its method, and whether the analysis meets the spring limits (None without a spring limit)."""
    v = s["verification"].get("spring_stress")
    if v is None:
        return None
    nlp, ana = v["nlp"], v["analysis"]
    limits = s["formulation"]["limits"]
    bounds = []
    if limits.get("spring_stress") is not None:
        bounds.append(f"stress amplitude at most {limits['spring_stress'] * MPA:g} MPa (optimize.limits.spring_stress)")
    if limits.get("goodman_safety") is not None:
        bounds.append(f"Goodman safety factor at least {limits['goodman_safety']:g} (optimize.limits.goodman_safety)")
    return Section(
        heading="The leaf springs' stress",
        intro=(
            "The largest bending stress amplitude over the leaf springs' corners at the optimum, as the NLP bounds "
            "it and by the analysis of the exported design (optimized.yaml):",
        ),
        header=("quantity", "NLP", "analysis of the exported design", "relative difference"),
        rows=(
            (
                "largest stress amplitude [MPa]",
                _cell(nlp["stress_amplitude_Pa"], MPA, ".4f"),
                _cell(ana["stress_amplitude_Pa"], MPA, ".4f"),
                _cell(v["relative_difference"], 1.0, ".2e"),
            ),
            ("Goodman safety factor", "-", _cell(ana["goodman_safety_factor"], 1.0, ".4f"), "-"),
        ),
        notes=(
            f"NLP: {nlp['method']}. Analysis: {ana['method']}.",
            f"Limits: {'; '.join(bounds)}. Met by the analysis of the exported design (tolerance "
            f"{v['tolerance']:g} relative): {'yes' if v['passed'] else 'NO'}.",
        ),
    )


def material_section(s: dict) -> Section | None:
    """The material: the NLP's prediction by (a) and its verification by (b) (None without a Kv band)."""
    if "predicted_material" not in s:
        return None
    pm = s["predicted_material"]
    kv = pm["throw_index"]
    kv_text = (
        f"Throw index Kv over the surface (the optimum's steady motion, "
        f"{s['methods']['predicted_material']['throw_index']} path): {kv['min']:.4f} to {kv['max']:.4f}, held in "
        f"the band {s['formulation']['limits']['throw_index']} by the NLP."
    )
    t = s["verification"].get("transport")
    if "transport_velocity" not in pm or t is None:
        return Section("The material", intro=(kv_text,))
    tv = pm["transport_velocity"]
    spread = "none (no transport)" if tv["spread"] is None else f"{tv['spread']:.4f}"
    tol = t["tolerances"]
    return Section(
        heading="The material",
        intro=(
            kv_text,
            f"Mean transport velocity {tv['mean'] * 1e3:.2f} mm/s, spread (max - min)/mean {spread}, by the throw "
            "solution (a) inside the NLP. Checked at every sieve point by the particle simulation (b) on the same "
            "motion (and by (b) with ample friction, the no-slip case (a) assumes):",
        ),
        verdict=f"{t['verdict'][0].upper() + t['verdict'][1:]}.",
        header=(
            "point",
            "Kv",
            "speed NLP [mm/s]",
            "speed (a) [mm/s]",
            "speed (b) [mm/s]",
            "(b) vs (a)",
            "flight (a)",
            "flight (b) vs (a)",
            "sliding (b)",
            "(b), ample friction, vs (a)",
        ),
        rows=tuple(
            (
                str(i),
                f"{p['throw_index_nlp']:.4f}",
                _cell(p["speed_nlp"], 1e3, ".2f"),
                _cell(p["speed_a"], 1e3, ".2f"),
                _cell(p["speed_b"], 1e3, ".2f"),
                _cell(p["transport_rel"], 1, ".2e"),
                _cell(p["flight_fraction_a"], 1, ".4f"),
                _cell(p["flight_rel"], 1, ".1e"),
                f"{_cell(p['slide_fraction_b'], 100, '.1f')} %",
                _cell(p["ample_rel"], 1, ".1e"),
            )
            for i, p in enumerate(t["per_point"])
        ),
        notes=(
            f"Tolerances: transport {100 * tol['transport_rtol']:g} % (optimize.verification.transport_rtol: (a) "
            f"neglects slip in contact, which (b) models), flight time {tol['flight_rtol']:g}, NLP vs (a) "
            f"{tol['nlp_vs_a']:g}, (b) at ample friction (mu = {t['ample_friction']:g}) vs (a) "
            f"{tol['ample_friction']:g}. Sliding: (b)'s time sliding over the deck per period.",
        ),
    )


def verification_sections(s: dict) -> list[Section]:
    """The sections an optimization's summary has, in the reports' order."""
    return [x for x in (stress_section(s), material_section(s)) if x is not None]
