"""Command line: parse, validate, call the library, write results (a thin layer)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import VsoptError


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="vsopt", description="Design tool for vibration separators (CasADi).")
    from . import __version__

    ap.add_argument("--version", action="version", version=f"vsopt {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    run = sub.add_parser("run", help="analyse (with an optimize: section, optimize) the separator of a config", description="Run the analyses of CONFIG; a config with an optimize: section is optimized, then verified.")
    run.add_argument("config", help="YAML config file, e.g. configs/baseline.yaml")
    run.add_argument("--out", metavar="DIR", help="output folder (default: results/<config name>)")
    run.add_argument("--quiet", action="store_true", help="no progress output")
    run.add_argument("--force", action="store_true",
                     help="replace an output folder that vsopt did not write or that holds another config's results")
    drawn = run.add_mutually_exclusive_group()
    drawn.add_argument("--figures", type=_figure_kinds, default=FIGURE_KINDS, metavar="KINDS",
                       help="what to draw: png (static figures), html (interactive report.html) or png,html (default)")
    drawn.add_argument("--no-figures", dest="figures", action="store_const", const=(), help="draw nothing")

    st = sub.add_parser("study", help="run a batch study (many analyses or optimizations)",
                        description="Run the cases of STUDY; finished cases are kept and skipped on a rerun.")
    st.add_argument("study", help="YAML study file, e.g. configs/studies/beta_sweep.yaml")
    st.add_argument("--out", metavar="DIR", help="output folder (default: results/<study name>)")
    st.add_argument("--workers", type=_positive_int, metavar="N", help="local worker processes (default: the cores)")
    st.add_argument("--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tcp://host:port) instead")
    st.add_argument("--retry-failed", action="store_true", help="run again the cases that failed before")
    st.add_argument("--quiet", action="store_true", help="no progress output")
    st.add_argument("--force", action="store_true",
                    help="write into an output folder that vsopt did not write or that holds other output")

    se = sub.add_parser("sensitivity", help="local, global and optimum sensitivities of a config",
                        description="Sensitivity report of CONFIG in results/<config name>/sensitivity/.")
    se.add_argument("config", help="YAML config file")
    se.add_argument("--out", metavar="DIR", help="output folder (default: results/<config name>/sensitivity)")
    se.add_argument("--samples", type=_positive_int, metavar="N", help="Sobol' base samples (a power of 2; overrides the config)")
    se.add_argument("--quiet", action="store_true", help="no progress output")
    se.add_argument("--force", action="store_true",
                    help="replace an output folder that vsopt did not write or that holds another config's results")
    return ap


#: What `vsopt run --figures` accepts (vsopt.report.FIGURE_KINDS, kept here so that parsing imports no report code).
FIGURE_KINDS = ("png", "html")


def _figure_kinds(text: str) -> tuple[str, ...]:
    kinds = tuple(k.strip() for k in text.split(",") if k.strip())
    for k in kinds:
        if k not in FIGURE_KINDS:
            raise argparse.ArgumentTypeError(f"unknown kind {k!r}; expected png, html or both (png,html)")
    if not kinds:
        raise argparse.ArgumentTypeError("expected png, html or both (png,html); for none use --no-figures")
    return kinds


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {text!r}") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected a positive whole number, got {v}")
    return v


class _Progress:
    """A tqdm bar over the pipeline's stages (on stderr)."""

    def __init__(self, total: int, quiet: bool):
        from tqdm import tqdm

        self.bar = tqdm(total=total, disable=quiet, unit="step", file=sys.stderr, leave=False, bar_format="{l_bar}{bar}| {n}/{total} [{elapsed}]")
        self.started = False

    def __call__(self, message: str) -> None:
        if self.started:
            self.bar.update(1)
        self.started = True
        self.bar.set_description(message)

    def close(self) -> None:
        self.bar.update(self.bar.total - self.bar.n)
        self.bar.close()


def _run(args) -> int:
    from .analysis.pipeline import run_analysis, stage_count
    from .config import load_config
    from .report import write_analysis
    from .report.output import Owner, prepare_output, results_folder

    loaded = load_config(args.config)
    out = Path(args.out) if args.out else results_folder("results", loaded.name)
    prepare_output(out, Owner.of_config("run", loaded), args.force)  # refuse before computing
    if loaded.config.optimize is not None:
        return _optimize(loaded, out, args.quiet, args.force, args.figures)
    progress = _Progress(stage_count(loaded.config) + 1, args.quiet)  # + writing results
    try:
        result = run_analysis(loaded, progress)
        progress("writing results")
        write_analysis(result, out, args.force, figures=args.figures)
    finally:
        progress.close()
    for warning in result.warnings:
        print(f"vsopt: warning: {warning}", file=sys.stderr)
    if not args.quiet:
        from .report.units import DISPLAY_UNIT, SCALE

        fn = ", ".join(f"{f:.3f}" for f in result.modal.natural_frequencies_hz)
        print(f"natural frequencies [Hz]: {fn}")
        a = result.steady()[0]
        print(f"steady amplitude ({result.steady_method}): "
              + ", ".join(f"{c} = {a[c] * SCALE:.4f} {DISPLAY_UNIT[c]}" for c in result.dominant_coordinates()))
        print(f"results written to {out}/")
    return 0


def _optimize(loaded, out: Path, quiet: bool, force: bool, figures: tuple[str, ...]) -> int:
    from .optimize.run import run_optimization, stage_count
    from .report.infeasible import write_infeasible
    from .report.optimization import write_optimization

    progress = _Progress(stage_count(loaded.config) + 1, quiet)
    try:
        result = run_optimization(loaded, progress)
        progress("writing results")
        if result.infeasible:
            write_infeasible(result, out, force)
        else:
            write_optimization(result, out, force, figures=figures)
    finally:
        progress.close()
    if result.infeasible:
        sol = result.final
        misses = ", ".join(f"{k} by {100 * m['excess']:.3g} %" for k, m in sol.misses.items() if m["missed"])
        if not quiet:
            print("closest design: " + ", ".join(f"{k} = {val:.6g}" for k, val in sol.design_dict().items()))
            print(f"results written to {out}/")
        print(f"vsopt: error: no design within the bounds meets every limit ({len(sol.attempts)} starts, all infeasible); "
              f"the closest design misses {misses} (see {out}/report.md)", file=sys.stderr)
        return 1
    v = result.verification
    if not quiet:
        g0, g1 = result.baseline.sieve.as_dict(), result.optimized.sieve.as_dict()
        for name, s in result.solutions.items():
            print(f"{name} path: {s.best.status}, {s.best.iterations} iterations, {s.best.seconds:.2f} s, objective {s.best.objective:.6g}")
        print("design: " + ", ".join(f"{k} = {val:.6g}" for k, val in result.final.design_dict().items()))
        print(f"along amplitude {g0['along_mean'] * 1e3:.4f} -> {g1['along_mean'] * 1e3:.4f} mm, "
              f"transverse ratio {g0['transverse_ratio_max']:.4f} -> {g1['transverse_ratio_max']:.4f}")
        print(f"verification by simulation: {'passed' if v['passed'] else 'FAILED'} "
              f"(along amplitude differs by {v['differences']['along_mean_rel']:.2e})")
        print(f"results written to {out}/")
    if not v["passed"]:
        print(f"vsopt: error: the optimum failed its verification (see {out}/summary.json, 'verification')", file=sys.stderr)
        return 1
    return 0


def _study(args) -> int:
    from tqdm import tqdm

    from .report.output import Owner, results_folder, study_folder
    from .study.cases import load_study
    from .study.executors import DaskCluster, ProcessPool
    from .study.report import write_study
    from .study.runner import StudyInterrupted, run_study

    ls = load_study(args.study)
    if args.scheduler and args.workers:
        print("vsopt: error: --workers and --scheduler exclude each other (the cluster has its own workers)", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else results_folder("results", ls.name)
    if args.scheduler:
        try:
            executor = DaskCluster(args.scheduler)
        except (OSError, TimeoutError, ValueError) as exc:
            print(f"vsopt: error: cannot reach the Dask scheduler {args.scheduler}: {exc}", file=sys.stderr)
            return 1
    else:
        executor = ProcessPool(args.workers)
    bar = tqdm(total=0, disable=args.quiet, unit="case", file=sys.stderr, leave=False)

    def progress(done: int, total: int, failed: int) -> None:
        bar.total = total
        bar.n = done
        bar.set_postfix(failed=failed)
        bar.refresh()

    with study_folder(out, Owner.of_study(ls), args.force), executor:  # locked for the whole run
        try:
            run = run_study(ls, executor, out, retry_failed=args.retry_failed, progress=progress)
        except StudyInterrupted as exc:
            print(f"vsopt: interrupted: {exc}", file=sys.stderr)
            return 130
        finally:
            bar.close()
        write_study(run)
    if not args.quiet:
        print(f"{len(ls.cases)} cases: {len(run.rows) - len(run.failed) - len(run.infeasible)} ok, "
              f"{len(run.infeasible)} infeasible, {len(run.failed)} failed; "
              f"this run: {run.ran} run, {run.skipped} skipped as finished ({run.seconds:.1f} s, {executor.name}, "
              f"{executor.workers} workers)")
        if run.stale:
            print(f"{len(run.stale)} stored cases no longer belong to the study (see report.md)")
        print(f"results written to {out}/")
    if run.lost:
        reason = run.lost[0][1].splitlines()[0]
        print(f"vsopt: error: {len(run.lost)} cases were lost to the {executor.name} ({reason}); "
              "they were not stored, so a rerun runs them", file=sys.stderr)
    if run.failed:
        print(f"vsopt: error: {len(run.failed)} of {len(ls.cases)} cases failed (see {out}/report.md); "
              "a rerun skips them unless --retry-failed", file=sys.stderr)
    return 1 if run.lost or run.failed else 0


def _sensitivity(args) -> int:
    from .config import load_config
    from .config.schema import SensitivitySettings
    from .report.output import Owner, prepare_output, results_folder
    from .sensitivity.report import findings, write_sensitivity
    from .sensitivity.run import run_sensitivity, stage_count

    loaded = load_config(args.config)
    settings = loaded.config.sensitivity or SensitivitySettings()
    if args.samples is not None:
        if args.samples & (args.samples - 1) or not 64 <= args.samples <= 65536:
            print(f"vsopt: error: --samples: expected a power of 2 between 64 and 65536, got {args.samples}", file=sys.stderr)
            return 2
        settings = settings.model_copy(update={"samples": args.samples})
    out = Path(args.out) if args.out else results_folder("results", loaded.name) / "sensitivity"
    prepare_output(out, Owner.of_config("sensitivity", loaded), args.force, keep=())
    progress = _Progress(stage_count(loaded.config) + 1, args.quiet)
    try:
        result = run_sensitivity(loaded, progress, settings)
        progress("writing the report")
        write_sensitivity(result, out, args.force)
    finally:
        progress.close()
    if not args.quiet:
        for line in findings(result):
            print(line)
        print(f"results written to {out}/")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (0 ok, 1 failed computation, 2 bad input)."""
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "run":
            return _run(args)
        if args.command == "study":
            return _study(args)
        if args.command == "sensitivity":
            return _sensitivity(args)
    except VsoptError as exc:
        print(f"vsopt: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except OSError as exc:  # disk full, permissions, ...: one line, no traceback
        where = f": {exc.filename}" if exc.filename else ""
        print(f"vsopt: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("vsopt: interrupted", file=sys.stderr)
        return 130
    return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
