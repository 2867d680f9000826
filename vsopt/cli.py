"""Command line: parse, validate, call the library, write results (a thin layer)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import VsoptError

EXAMPLES = """\
examples:
  vsopt init my_separator.yaml                 a commented starter config (--from baseline|optimize|study)
  vsopt check my_separator.yaml                validate; print the resolved config (SI with units, defaults)
  vsopt run configs/baseline.yaml              the paper's study -> results/baseline/
  vsopt run configs/baseline.yaml --set parameters.beta="45 deg" -o results/beta45
  vsopt run configs/optimize.yaml              optimize the design (the paper's isolation kept), verify it
  vsopt study configs/studies/beta_sweep.yaml  many cases (process pool; --scheduler for Dask)
  vsopt sensitivity configs/optimize_amplitude.yaml   local, global and optimum sensitivities
  vsopt schema > vsopt-config.schema.json      JSON Schema of a config, for editors

exit codes:
  0    ok
  1    a failed computation: a solver or integration failure, an infeasible design, a failed verification,
       failed study cases
  2    bad input: config, study file or arguments (one line per problem), or a missing optional extra
  130  interrupted (Ctrl-C)
"""

SET_HELP = (
    'override a config value by its dotted key (repeatable), validated like the file: --set parameters.beta="45 deg"'
)


def _parser() -> argparse.ArgumentParser:
    from . import __version__

    ap = argparse.ArgumentParser(
        prog="vsopt",
        description="Design tool for vibration separators (CasADi).",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("-V", "--version", action="version", version=f"vsopt {__version__}")
    ap.add_argument("-q", "--quiet", action="store_true", help="no progress or summary output (errors still shown)")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def command(name: str, help: str, description: str) -> argparse.ArgumentParser:
        p = sub.add_parser(
            name,
            help=help,
            description=description,
            epilog=EXAMPLES,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        # SUPPRESS: a -q before the subcommand is not reset by the subcommand's default
        p.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help="no progress output")
        return p

    run = command(
        "run",
        "analyse (with an optimize: section, optimize) the separator of a config",
        "Run the analyses of CONFIG; a config with an optimize: section is optimized, then verified.",
    )
    run.add_argument("config", help="YAML config file, e.g. configs/baseline.yaml")
    run.add_argument("-o", "--out", metavar="DIR", help="output folder (default: results/<config name>)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)
    run.add_argument(
        "--force",
        action="store_true",
        help="replace an output folder that vsopt did not write or that holds another config's results",
    )
    drawn = run.add_mutually_exclusive_group()
    drawn.add_argument(
        "--figures",
        type=_figure_kinds,
        default=FIGURE_KINDS,
        metavar="KINDS",
        help="what to draw: png (static figures), html (interactive report.html) or png,html (default)",
    )
    drawn.add_argument("--no-figures", dest="figures", action="store_const", const=(), help="draw nothing")

    st = command(
        "study",
        "run a batch study (many analyses or optimizations)",
        "Run the cases of STUDY; finished cases are kept and skipped on a rerun.",
    )
    st.add_argument("study", help="YAML study file, e.g. configs/studies/beta_sweep.yaml")
    st.add_argument("-o", "--out", metavar="DIR", help="output folder (default: results/<study name>)")
    st.add_argument("--workers", type=_positive_int, metavar="N", help="local worker processes (default: the cores)")
    st.add_argument(
        "--scheduler", metavar="ADDRESS", help="run on this Dask scheduler (tcp://host:port) instead; needs vsopt[dask]"
    )
    st.add_argument("--retry-failed", action="store_true", help="run again the cases that failed before")
    st.add_argument(
        "--force",
        action="store_true",
        help="write into an output folder that vsopt did not write or that holds other output",
    )

    se = command(
        "sensitivity",
        "local, global and optimum sensitivities of a config (needs vsopt[sensitivity])",
        "Sensitivity report of CONFIG in results/<config name>/sensitivity/.",
    )
    se.add_argument("config", help="YAML config file")
    se.add_argument("-o", "--out", metavar="DIR", help="output folder (default: results/<config name>/sensitivity)")
    se.add_argument(
        "--samples", type=_positive_int, metavar="N", help="Sobol' base samples (a power of 2; overrides the config)"
    )
    se.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)
    se.add_argument(
        "--force",
        action="store_true",
        help="replace an output folder that vsopt did not write or that holds another config's results",
    )

    ch = command(
        "check",
        "validate a config and print it resolved, without running",
        "Validate CONFIG (with any --set) and print the resolved config: every value in SI with its unit, "
        "defaults filled in. Nothing is computed or written.",
    )
    ch.add_argument("config", help="YAML config file")
    ch.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)

    from .config.starter import STARTERS

    it = command(
        "init",
        "write a commented starter config",
        "Write NAME.yaml, a commented starter config named NAME, from an example shipped with vsopt. "
        "An existing file is never overwritten.",
    )
    it.add_argument("path", metavar="NAME.yaml", help="the file to write (its stem becomes the config's name:)")
    it.add_argument(
        "--from",
        dest="starter",
        choices=list(STARTERS),
        default="baseline",
        help="the example to start from: the paper's machine, a design optimization, or a batch study "
        "(with its base config beside it); default baseline",
    )

    command(
        "schema",
        "print the JSON Schema of a config",
        "Print the JSON Schema of a config file (for editors: "
        "completion and checks). A quantity is a number in SI or a string with a unit.",
    )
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


def _no_bar(quiet: bool) -> bool:
    """Progress bars only on a terminal: redrawn lines are carriage-return junk in a log or CI output."""
    isatty = getattr(sys.stderr, "isatty", None)
    return quiet or not (isatty is not None and isatty())


def _overrides(assignments: list[str]) -> dict:
    """The --set KEY=VALUE arguments as dotted-key overrides; a key given twice is refused."""
    from .config.overrides import parse_assignment
    from .errors import ConfigError

    out = {}
    for text in assignments:
        key, value = parse_assignment(text)
        if key in out:
            raise ConfigError(
                "--set argument", [f"{key}: given twice ({out[key]!r} and {value!r}); give each key once"]
            )
        out[key] = value
    return out


def _load(path: str, assignments: list[str]):
    """The validated config of PATH with its --set overrides (their problems name --set)."""
    from .config import load_config
    from .errors import ConfigError

    overrides = _overrides(assignments)
    try:
        return load_config(path, overrides)
    except ConfigError as exc:
        if not overrides:
            raise
        raise ConfigError(f"{path} with --set {' '.join(assignments)}", exc.problems) from None


class _Progress:
    """A tqdm bar over the pipeline's stages (on stderr)."""

    def __init__(self, total: int, quiet: bool):
        from tqdm import tqdm

        self.bar = tqdm(
            total=total,
            disable=_no_bar(quiet),
            unit="step",
            file=sys.stderr,
            leave=False,
            bar_format="{l_bar}{bar}| {n}/{total} [{elapsed}]",
        )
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
    from .report import write_analysis
    from .report.output import Owner, prepare_output, results_folder

    loaded = _load(args.config, args.set)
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
        print(
            f"steady amplitude ({result.steady_method}): "
            + ", ".join(f"{c} = {a[c] * SCALE:.4f} {DISPLAY_UNIT[c]}" for c in result.dominant_coordinates())
        )
        print(f"results written to {out}/")
    return 0


def _optimize(loaded, out: Path, quiet: bool, force: bool, figures: tuple[str, ...]) -> int:
    from .config.units import written
    from .optimize.design import variable_unit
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
        print(
            f"vsopt: error: no design within the bounds meets every limit ({len(sol.attempts)} starts, all infeasible); "
            f"the closest design misses {misses} (see {out}/report.md)",
            file=sys.stderr,
        )
        return 1
    v = result.verification
    if not quiet:
        g0, g1 = result.baseline.sieve.as_dict(), result.optimized.sieve.as_dict()
        for name, s in result.solutions.items():
            print(
                f"{name} path: {s.best.status}, {s.best.iterations} iterations, {s.best.seconds:.2f} s, objective {s.best.objective:.6g}"
            )
        design = result.final.design_dict()
        print("design: " + ", ".join(f"{k} = {written(val, variable_unit(k))}" for k, val in design.items()))
        print(
            f"along amplitude {g0['along_mean'] * 1e3:.4f} -> {g1['along_mean'] * 1e3:.4f} mm, "
            f"transverse ratio {g0['transverse_ratio_max']:.4f} -> {g1['transverse_ratio_max']:.4f}"
        )
        print(
            f"verification by simulation: {'passed' if v['passed'] else 'FAILED'} "
            f"(along amplitude differs by {v['differences']['along_mean_rel']:.2e})"
        )
        if "transport" in v:
            t = result.final.throw
            spread = "none" if t["spread"] is None else f"{t['spread']:.4f}"
            print(
                f"transport (throw solution (a)): mean {t['mean'] * 1e3:.2f} mm/s, spread {spread}, "
                f"Kv {t['throw_index'].min():.4f} to {t['throw_index'].max():.4f}; particle simulation (b): {v['transport']['verdict']}"
            )
        print(f"results written to {out}/")
    if not v["passed"]:
        why = f": {v['transport']['verdict']}" if "transport" in v and not v["transport"]["passed"] else ""
        print(
            f"vsopt: error: the optimum failed its verification{why} (see {out}/summary.json, 'verification')",
            file=sys.stderr,
        )
        return 1
    return 0


def _study(args) -> int:
    from tqdm import tqdm

    from .api import run_study
    from .report.output import results_folder
    from .study.cases import load_study
    from .study.executors import DaskCluster, ProcessPool
    from .study.runner import StudyInterrupted

    ls = load_study(args.study)
    if args.scheduler and args.workers:
        print(
            "vsopt: error: --workers and --scheduler exclude each other (the cluster has its own workers)",
            file=sys.stderr,
        )
        return 2
    out = Path(args.out) if args.out else results_folder("results", ls.name)
    if args.scheduler:
        from .extras import require_extra

        require_extra("dask")
        try:
            executor = DaskCluster(args.scheduler)
        except (OSError, TimeoutError, ValueError) as exc:
            print(f"vsopt: error: cannot reach the Dask scheduler {args.scheduler}: {exc}", file=sys.stderr)
            return 1
    else:
        executor = ProcessPool(args.workers)
    bar = tqdm(total=0, disable=_no_bar(args.quiet), unit="case", file=sys.stderr, leave=False)

    def progress(done: int, total: int, failed: int) -> None:
        bar.total = total
        bar.n = done
        bar.set_postfix(failed=failed)
        bar.refresh()

    try:  # the study folder is locked for the whole run
        run = run_study(ls, executor, out, retry_failed=args.retry_failed, force=args.force, progress=progress)
    except StudyInterrupted as exc:
        print(f"vsopt: interrupted: {exc}", file=sys.stderr)
        return 130
    finally:
        bar.close()
    if not args.quiet:
        print(
            f"{len(ls.cases)} cases: {len(run.rows) - len(run.failed) - len(run.infeasible)} ok, "
            f"{len(run.infeasible)} infeasible, {len(run.failed)} failed; "
            f"this run: {run.ran} run, {run.skipped} skipped as finished ({run.seconds:.1f} s, {executor.name}, "
            f"{executor.workers} workers)"
        )
        if run.stale:
            print(f"{len(run.stale)} stored cases no longer belong to the study (see report.md)")
        print(f"results written to {out}/")
    if run.lost:
        reason = run.lost[0][1].splitlines()[0]
        print(
            f"vsopt: error: {len(run.lost)} cases were lost to the {executor.name} ({reason}); "
            "they were not stored, so a rerun runs them",
            file=sys.stderr,
        )
    if run.failed:
        print(
            f"vsopt: error: {len(run.failed)} of {len(ls.cases)} cases failed (see {out}/report.md); "
            "a rerun skips them unless --retry-failed",
            file=sys.stderr,
        )
    return 1 if run.lost or run.failed else 0


def _sensitivity(args) -> int:
    from .config.schema import SensitivitySettings
    from .extras import require_extra
    from .report.output import Owner, prepare_output, results_folder
    from .sensitivity.report import findings, write_sensitivity
    from .sensitivity.run import run_sensitivity, stage_count

    require_extra("sensitivity")  # before any work
    loaded = _load(args.config, args.set)
    settings = loaded.config.sensitivity or SensitivitySettings()
    if args.samples is not None:
        if args.samples & (args.samples - 1) or not 64 <= args.samples <= 65536:
            print(
                f"vsopt: error: --samples: expected a power of 2 between 64 and 65536, got {args.samples}",
                file=sys.stderr,
            )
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


def _check(args) -> int:
    from .config.describe import resolved_text

    loaded = _load(args.config, args.set)
    if not args.quiet:
        print(resolved_text(loaded), end="")
    return 0


def _init(args) -> int:
    from .config.starter import write_starter

    written = write_starter(args.path, args.starter)
    if not args.quiet:
        for p in written:
            print(f"wrote {p}")
        verb = "study" if args.starter == "study" else "run"
        print(f"next: vsopt check {written[0]}; vsopt {verb} {written[0]}")
    return 0


def _schema(args) -> int:
    import json

    from .config.describe import config_schema

    print(json.dumps(config_schema(), indent=2))
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (0 ok, 1 failed computation, 2 bad input, 130 interrupted)."""
    parser = _parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version (0) and bad arguments (2): returned, as every exit code
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    commands = {
        "run": _run,
        "study": _study,
        "sensitivity": _sensitivity,
        "check": _check,
        "init": _init,
        "schema": _schema,
    }  # looked up per call, so that a test may replace one
    try:
        return commands[args.command](args)
    except VsoptError as exc:
        print(f"vsopt: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except BrokenPipeError:  # the reader went away (`vsopt schema | head`): stop quietly, as a Unix tool does
        _silence_stdout()
        return 141  # 128 + SIGPIPE, the status a shell reports for a writer killed by SIGPIPE
    except OSError as exc:  # disk full, permissions, ...: one line, no traceback
        where = f": {exc.filename}" if exc.filename else ""
        print(f"vsopt: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("vsopt: interrupted", file=sys.stderr)
        return 130


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that the interpreter's final flush of a closed pipe raises nothing."""
    import os

    try:
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
    except (OSError, ValueError):  # no real file descriptor (a test's captured stdout)
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
