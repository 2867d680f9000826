"""The golden summary of the baseline: the figures the README quotes, with tolerances from the physics.

``tests/golden/baseline_summary.json`` holds selected numbers of ``vsopt run configs/baseline.yaml``'s
summary.json (SI, full precision), each with the method that produced it and a tolerance that method
justifies, and the README's printed figures (the value rounded as printed). A test runs a fresh baseline
analysis and compares (:func:`compare`), and checks that every printed figure is still in README.md.

Regenerate it after a change that is meant to move the figures (and say why in the commit)::

    python -m vsopt.golden --write       # writes tests/golden/baseline_summary.json
    python -m vsopt.golden               # compares a fresh run with it; exit 1 on a difference
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

__all__ = ["GOLDEN", "compare", "golden_summary", "lookup", "printed_figures", "tolerance"]

ROOT = Path(__file__).resolve().parents[1]
#: The golden file and the config it is the summary of (paths in a checkout).
GOLDEN = ROOT / "tests" / "golden" / "baseline_summary.json"
CONFIG = ROOT / "configs" / "baseline.yaml"

#: Relative tolerance of each method. Linear algebra (eigen-analysis, the harmonic solve of the 6 x 6
#: system) is exact to rounding: 1e-9 leaves seven digits above double precision for the conditioning.
#: Everything read from a simulation (the steady window, its FFT line, the matrix pencil of the free decay)
#: carries the integrator's error: 100 x simulation.reltol (1e-8 in the baseline), the margin the README's
#: harmonic-vs-simulated agreement (7e-9) leaves.
TOLERANCE = {"modal": 1e-9, "harmonic": 1e-9, "simulated": 1e-6, "matrix pencil": 1e-6, "fft": 1e-6}


def tolerance(method: str, unit: str) -> dict:
    """``rtol`` of the method; ratios and angles (unit 1 or rad, of order 0.01-1) also get it as an absolute
    ``atol``, so that a small ratio (an ellipticity of 0.056) is not held to more digits than the method has;
    a dimensional value (m, Hz, N) has no absolute slack."""
    rtol = TOLERANCE[method]
    return {"rtol": rtol, "atol": rtol if unit in ("1", "rad") else 0.0}


#: The golden keys (dotted paths into summary.json; a list's items all compared) and their method.
KEYS = (
    ("natural_frequencies_hz", "modal"),
    ("damped_frequencies_hz", "modal"),
    ("damping_ratios", "modal"),
    ("resonance_margin.relative", "modal"),
    ("steady_amplitude_harmonic.y", "harmonic"),
    ("steady_amplitude_harmonic.psi", "harmonic"),
    *(
        (f"sieve_harmonic.{k}", "harmonic")
        for k in ("along_mean", "along_spread", "transverse_ratio_max", "ellipticity_max", "direction_error_max")
    ),
    ("steady_amplitude.y", "simulated"),
    ("steady_amplitude.psi", "simulated"),
    *(
        (f"sieve.{k}", "simulated")
        for k in ("along_mean", "along_spread", "transverse_ratio_max", "ellipticity_max", "direction_error_max")
    ),
    ("spectrum_drive_amplitude.y", "fft"),
    ("spectrum_drive_amplitude.psi", "fft"),
    ("free_decay_modes.frequency_hz", "matrix pencil"),
    ("free_decay_modes.damping_ratio", "matrix pencil"),
    ("foundation.force_amplitude_N.resultant", "harmonic"),
    ("foundation.transmissibility", "harmonic"),
    ("foundation.isolation_ratio_min", "modal"),
)

#: Figures the README prints: (key, display scale, format, the text after the number in README.md); a list's
#: items printed together (``3.3066, 17.5136, ...``) or, with ``after`` on each, one by one.
PRINTED = (
    ("natural_frequencies_hz", 1.0, ".4f", ""),
    ("steady_amplitude.y", 1e3, ".4f", " mm"),
    ("steady_amplitude.psi", 1e3, ".4f", " mrad"),
    ("sieve.along_mean", 1e3, ".4f", " mm"),
    ("foundation.force_amplitude_N.resultant", 1.0, ".2f", " N"),
    ("foundation.transmissibility", 1.0, ".4f", ""),
    ("foundation.isolation_ratio_min", 1.0, ".2f", ""),
    ("free_decay_modes.frequency_hz", 1.0, ".6f", " Hz each"),
)


def lookup(summary: dict, key: str):
    """The value at a dotted ``key``; through a list, the list of its items' values."""
    value = summary
    for i, part in enumerate(key.split(".")):
        if isinstance(value, list):
            return [lookup(v, ".".join(key.split(".")[i:])) for v in value]
        value = value[part]
    return value


def printed(value, scale: float, fmt: str, after: str) -> str | list[str]:
    """``value`` as the README prints it: a list joined by ``', '`` then ``after``; with ``after`` ending in
    `` each``, one text per item (``['3.277401 Hz', ...]``)."""
    items = value if isinstance(value, list) else [value]
    if after.endswith(" each"):
        return [f"{v * scale:{fmt}}{after.removesuffix(' each')}" for v in items]
    return ", ".join(f"{v * scale:{fmt}}" for v in items) + after


def golden_summary(summary: dict) -> dict:
    """The golden file's content for a baseline ``summary`` (as :func:`~vsopt.report.summary.analysis_summary`)."""
    units = summary["units"]
    values = {}
    for key, method in KEYS:
        values[key] = {
            "value": lookup(summary, key),
            "unit": units[key],
            "method": method,
            **tolerance(method, units[key]),
        }
    return {
        "about": "the baseline's summary.json figures the README quotes; regenerate: python -m vsopt.golden --write",
        "config": "configs/baseline.yaml",
        "tolerances": "modal, harmonic: rounding of double-precision linear algebra; simulated, matrix pencil, fft: "
        "100 x simulation.reltol (see vsopt/golden.py)",
        "values": values,
        "printed": [
            {"key": k, "scale": s, "format": f, "after": a, "text": printed(lookup(summary, k), s, f, a)}
            for k, s, f, a in PRINTED
        ],
    }


def _close(a: float, b: float, rtol: float, atol: float) -> bool:
    return math.isfinite(a) and abs(a - b) <= atol + rtol * abs(b)


def compare(summary: dict, golden: dict) -> list[str]:
    """What in ``summary`` differs from ``golden`` beyond its tolerances (empty: agrees); each line names the
    key, both values, the difference and the tolerance."""
    problems = []
    for key, g in golden["values"].items():
        try:
            fresh = lookup(summary, key)
        except (KeyError, TypeError):
            problems.append(f"{key}: missing from the summary")
            continue
        want = g["value"] if isinstance(g["value"], list) else [g["value"]]
        got = fresh if isinstance(fresh, list) else [fresh]
        if len(got) != len(want):
            problems.append(f"{key}: {len(got)} values, the golden file has {len(want)}")
            continue
        for i, (a, b) in enumerate(zip(got, want)):
            if not _close(float(a), float(b), g["rtol"], g["atol"]):
                where = f"{key}[{i}]" if len(want) > 1 else key
                problems.append(
                    f"{where} ({g['method']}): {a!r} {g['unit']}, golden {b!r}: differs by "
                    f"{abs(a - b):.3g} (tolerance {g['atol']:g} + {g['rtol']:g} x |golden|)"
                )
        if summary.get("units", {}).get(key, g["unit"]) != g["unit"]:
            problems.append(f"{key}: unit {summary['units'][key]}, golden {g['unit']}")
    for p in golden["printed"]:
        fresh = lookup(summary, p["key"])
        tol = golden["values"].get(p["key"], {"rtol": 0.0, "atol": 0.0})
        if not _prints_as(fresh, p, tol["rtol"], tol["atol"]):
            text = printed(fresh, p["scale"], p["format"], p["after"])
            problems.append(f"{p['key']}: prints as {text!r}, the README's figure is {p['text']!r}")
    return problems


def _prints_as(fresh, p: dict, rtol: float, atol: float) -> bool:
    """Whether the README's printed figure stands for ``fresh``: within half a unit of its last printed digit
    plus the value's tolerance (a figure at a rounding boundary may print either way within the tolerance)."""
    texts = p["text"] if isinstance(p["text"], list) else [p["text"]]
    shown = [float(x) for t in texts for x in t.removesuffix(p["after"].removesuffix(" each")).split(", ")]
    values = fresh if isinstance(fresh, list) else [fresh]
    if len(shown) != len(values):
        return False
    digits = int(p["format"].strip(".f"))
    half = 0.5 * 10.0**-digits
    return all(
        abs(v * p["scale"] - x) <= half + (atol + rtol * abs(v)) * abs(p["scale"]) * (1 + 1e-9)
        for v, x in zip(values, shown)
    )


def printed_figures(golden: dict) -> list[str]:
    """The README's figures as printed (each must appear in README.md)."""
    out = []
    for p in golden["printed"]:
        out += p["text"] if isinstance(p["text"], list) else [p["text"]]
    return out


def _fresh_summary() -> dict:
    from .analysis.pipeline import run_analysis
    from .config import load_config
    from .report.summary import analysis_summary
    from .report.writing import to_jsonable

    return to_jsonable(analysis_summary(run_analysis(load_config(CONFIG))))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m vsopt.golden", description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", action="store_true", help=f"write {GOLDEN.relative_to(ROOT)} from a fresh run")
    args = parser.parse_args(argv)
    if not CONFIG.is_file() or not (args.write or GOLDEN.is_file()):
        print(
            f"python -m vsopt.golden: error: needs a checkout of vsopt ({CONFIG.relative_to(ROOT)} and "
            f"{GOLDEN.relative_to(ROOT)} under {ROOT}); an installed package has neither",
            file=sys.stderr,
        )
        return 2
    summary = _fresh_summary()
    if args.write:
        GOLDEN.parent.mkdir(parents=True, exist_ok=True)
        GOLDEN.write_text(json.dumps(golden_summary(summary), indent=2) + "\n", encoding="utf-8")
        print(f"wrote {GOLDEN}")
        return 0
    problems = compare(summary, json.loads(GOLDEN.read_text(encoding="utf-8")))
    for p in problems:
        print(p, file=sys.stderr)
    print("the baseline agrees with the golden summary" if not problems else f"{len(problems)} differences")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
