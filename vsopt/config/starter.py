"""Starter configs for ``vsopt init``: the example configs shipped inside the package, renamed.

The examples are copies of the repository's ``configs/`` (a test keeps them identical), so that a
pip-installed user has them too.
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

from ..errors import ConfigError, FileExistsRefused

__all__ = ["EXAMPLES", "STARTERS", "example_text", "starter_files", "write_starter"]

#: The example configs in ``vsopt/examples/`` (relative paths; the study's base is ``../optimize.yaml``).
EXAMPLES = (
    "baseline.yaml",
    "optimize.yaml",
    "optimize_amplitude.yaml",
    "optimized.yaml",
    "rundown.yaml",
    "startup_dc.yaml",
    "throw.yaml",
    "optimize_throw.yaml",
    "studies/beta_sweep.yaml",
    "studies/isolation.yaml",
    "studies/throw_angle.yaml",
    "studies/tolerance.yaml",
)

#: ``vsopt init --from KIND``: the example each starter is made from.
STARTERS = {"baseline": "baseline.yaml", "optimize": "optimize.yaml", "study": "studies/beta_sweep.yaml"}


def exists_message(path: Path, role: str = "") -> str:
    """Why ``vsopt init`` writes nothing over ``path``, and what to do instead."""
    return (
        f"{path}{role} exists already, so nothing was written. vsopt init does not overwrite a file and has no "
        "--force (a config you may have edited is yours): remove or rename it yourself to write a fresh starter "
        "there, or choose another NAME.yaml"
    )


_NAME_LINE = re.compile(r"^name:.*$", re.MULTILINE)
_BASE_LINE = re.compile(r"^base:.*$", re.MULTILINE)
_NAME_OK = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


def example_text(relative: str) -> str:
    """The text of a shipped example config (``"baseline.yaml"``, ``"studies/beta_sweep.yaml"``)."""
    if relative not in EXAMPLES:
        raise ValueError(f"no example {relative!r}; expected one of {', '.join(EXAMPLES)}")
    return resources.files("vsopt").joinpath("examples", *relative.split("/")).read_text(encoding="utf-8")


def _renamed(text: str, name: str, header: str) -> str:
    line = f"name: {name}"
    text = _NAME_LINE.sub(line, text, count=1) if _NAME_LINE.search(text) else f"{line}\n{text}"
    return header + text


def starter_files(path: str | Path, kind: str = "baseline") -> dict[Path, str]:
    """The files ``vsopt init PATH --from KIND`` writes: the config (``name:`` the file's stem), and
    for a study also its base config ``<stem>_base.yaml`` beside it (from the amplitude-optimization example,
    the base of the example study).

    Raises
    ------
    ConfigError
        For an unknown kind, a file name that is not ``NAME.yaml``, or a stem that cannot name a
        results folder (exit code 2).
    """
    path = Path(path)
    if kind not in STARTERS:
        raise ConfigError("--from", [f"unknown starter {kind!r}; expected one of: {', '.join(STARTERS)}"])
    if path.suffix not in (".yaml", ".yml"):
        raise ConfigError(
            str(path), [f"expected a file name ending in .yaml, such as my_separator.yaml, got {path.name!r}"]
        )
    stem = path.stem
    from .schema import plain_name_problem  # pydantic only when a starter is written, not for --help

    problem = plain_name_problem(stem)
    if problem is None and not _NAME_OK.fullmatch(stem):
        problem = "expected letters, digits, '_', '-' and '.', starting with a letter, digit or '_'"
    if problem is not None:
        raise ConfigError(str(path), [f"the file's stem {stem!r} becomes the results folder's name: {problem}"])
    source = STARTERS[kind]
    header = f"# Starter written by `vsopt init --from {kind}` (from the example {source}). Run it with\n"
    if kind != "study":
        header += f"#   vsopt run {path.name}\n"
        return {path: _renamed(example_text(source), stem, header)}
    base = path.with_name(f"{stem}_base{path.suffix}")
    header += f"#   vsopt study {path.name}\n# Its base config is {base.name}, written beside it.\n"
    study = _BASE_LINE.sub(f"base: {base.name}", example_text(source), count=1)
    base_header = (
        f"# Starter written by `vsopt init --from study` as the base of {path.name} "
        "(example optimize_amplitude.yaml).\n"
    )
    return {
        path: _renamed(study, stem, header),
        base: _renamed(example_text("optimize_amplitude.yaml"), base.stem, base_header),
    }


def write_starter(path: str | Path, kind: str = "baseline") -> list[Path]:
    """Write the starter files (see :func:`starter_files`); never overwrites anything.

    Every file is checked before any is written, and each is created exclusively, so a file that
    appears meanwhile is not replaced either.

    Raises
    ------
    ConfigError
        For a bad name or kind (exit code 2).
    FileExistsRefused
        If a file exists already (exit code 2); then none is written.
    """
    files = starter_files(path, kind)
    first = next(iter(files))
    roles = {p: "" if p == first else f" (the base config of {first.name})" for p in files}
    existing = [p for p in files if p.exists() or p.is_symlink()]
    if existing:
        raise FileExistsRefused(exists_message(existing[0], roles[existing[0]]))
    written = []
    for p, text in files.items():
        try:
            with open(p, "x", encoding="utf-8") as fh:
                fh.write(text)
        except FileExistsError:
            raise FileExistsRefused(exists_message(p, roles[p])) from None
        written.append(p)
    return written
