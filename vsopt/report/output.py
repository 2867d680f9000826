"""Write results without ever losing or deleting what the user owns.

A results folder is built beside its target and swapped in; vsopt replaces only a folder it wrote
itself (it leaves a marker file, :data:`MARKER`, naming the command and the config), and only one
vsopt writes a folder at a time (an ``fcntl.flock`` on a lock file beside it).

The swap, for a target ``T`` in ``P``, with one random token per swap::

    P/.T.vsopt-tmp-<token>   the new folder, built whole, its marker written last
    P/.T.vsopt-old-<token>   the old folder, moved aside
    P/.T.vsopt-lock          the lock file (left in place: unlinking lock files races)

Steps: rename ``T`` aside to ``old``; move the entries of other commands (``keep``) from ``old`` into
``tmp``; rename ``tmp`` to ``T``; remove ``old``. Each step is one rename, so the old or the new folder
exists whole at every instant. A process killed between the renames leaves ``T`` missing beside its
``old`` (and a complete ``tmp``); the next writer of ``T`` finishes that swap (the new folder was complete)
or, without a complete ``tmp``, puts the old one back, before anything else. Temporaries found while
holding the lock belong to no live writer: they are removed.
"""

from __future__ import annotations

import fcntl
import hashlib
import json
import os
import re
import secrets
import shutil
import time
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path

from .. import __version__
from ..config.schema import plain_name_problem
from ..errors import VsoptError

#: The file vsopt leaves in every folder it writes (JSON: command, config, content hash, version).
MARKER = ".vsopt-output"

#: Subfolders that other commands write inside a run's folder: a new run keeps them.
OTHER_COMMANDS = ("sensitivity",)

#: How long a writer waits for another writer of the same folder (the swap itself takes seconds).
LOCK_WAIT_S = 120.0


class OutputError(VsoptError):
    """Results could not be written (an OS error: disk full, permissions); the previous ones are unchanged."""


class OutputRefused(VsoptError):
    """The output would replace something vsopt did not write, or another config's results."""

    exit_code = 2


class OutputBusy(VsoptError):
    """Another vsopt process is writing the same output folder."""


_PART = ".vsopt-part-"


def write_atomic(path: Path, data: bytes) -> None:
    """Write a file beside its target, then rename it over: readers see the old or the new file whole.

    The partial file is removed on any failure (a full disk leaves nothing behind; the OSError names
    ``path``); it is created with mode 0666 less the umask, like any other file the user writes.
    """
    path = Path(path)
    while True:
        tmp = path.with_name(f".{path.name}{_PART}{secrets.token_hex(4)}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
            break
        except FileExistsError:
            continue
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror, str(path)) from None
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException as exc:
        with _quiet():
            os.unlink(tmp)
        if isinstance(exc, OSError):
            raise OSError(exc.errno, exc.strerror, str(path)) from None
        raise


@dataclass(frozen=True)
class Owner:
    """What writes a folder: the command and the config (or study) file, by path and content hash."""

    kind: str  # "run" (analysis or optimization), "sensitivity", "study"
    source: str  # the config or study file, absolute
    digest: str  # hash of its validated content
    name: str

    @classmethod
    def of_config(cls, kind: str, loaded) -> Owner:
        return cls(kind, str(Path(loaded.source).resolve()), loaded.hash, loaded.name)

    @classmethod
    def of_study(cls, ls) -> Owner:
        blob = json.dumps(ls.study.model_dump(mode="json"), sort_keys=True) + ls.base.hash
        return cls("study", str(Path(ls.source).resolve()), hashlib.sha256(blob.encode()).hexdigest()[:16], ls.name)

    def marker(self, files: list[str] | None = None) -> bytes:
        """The marker's content; ``files``: the entries vsopt wrote (None for a folder written in place)."""
        data = {
            "written_by": f"vsopt {__version__}",
            "command": self.kind,
            "name": self.name,
            "source": self.source,
            "config_hash": self.digest,
            "written_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        }
        if files is not None:
            data["files"] = sorted(files)
        return (json.dumps(data, indent=2) + "\n").encode()


def results_folder(parent: str | Path, name: str) -> Path:
    """``parent/name`` for a config's or study's name, refused unless the name is one plain folder name.

    The name comes from ``name:`` (validated by the schema) or the file's stem (``..yaml`` has the stem
    ``.``); a plain name (no ``.`` or ``..``, no separator) makes the folder a child of ``parent``,
    never ``parent`` itself or above it.
    """
    problem = plain_name_problem(name)
    if problem is not None:
        raise OutputRefused(
            f"cannot name a results folder {name[:60]!r}: {problem}; give the config a name: (or the command --out DIR)"
        )
    return Path(parent) / name


def read_marker(folder: Path) -> dict | None:
    """The marker of a folder vsopt wrote (``{}`` if unreadable), or None if it has none."""
    path = Path(folder) / MARKER
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _never_replaced(target: Path, owner: Owner) -> str | None:
    """Why ``target`` may not be replaced even with --force (it holds the work or the config)."""
    cwd = Path.cwd().resolve()
    if target == cwd or target in cwd.parents:
        return "it is or contains the working directory"
    home = Path.home().resolve()
    if target == home or target in home.parents:
        return "it is or contains the home folder"
    if Path(owner.source) == target or target in Path(owner.source).parents:
        return f"it holds the file being run ({owner.source})"
    return None


def check_replaceable(
    target: str | Path, owner: Owner, force: bool = False, keep: tuple[str, ...] = OTHER_COMMANDS
) -> None:
    """Raise :class:`OutputRefused` unless ``owner`` may replace (or, for a study, write into) ``target``.

    Allowed: nothing there; an empty folder; a folder vsopt wrote for the same command and the same
    config (same file, or same content); a folder holding only other commands' vsopt output (``keep``).
    With ``force`` any file or folder, except one that holds the working directory or the file being run.
    """
    target = Path(target).resolve()
    if not os.path.lexists(target):
        return
    why = _never_replaced(target, owner)
    if why is not None:
        raise OutputRefused(f"{target} cannot be the output folder: {why}; choose another --out")
    if force:
        return
    advice = (
        "choose another --out, or add --force to replace it"
        if owner.kind != "study"
        else "choose another --out, or add --force to write the study into it"
    )
    if not target.is_dir():
        raise OutputRefused(f"{target} exists and is not a folder; vsopt does not replace it: {advice}")
    marker = read_marker(target)
    if marker is None:
        entries = sorted(p.name for p in target.iterdir())
        ours = {e for e in entries if (e in keep and read_marker(target / e) is not None) or _OWN.fullmatch(e)}
        foreign = [e for e in entries if e not in ours]
        if foreign:
            shown = ", ".join(foreign[:3]) + (", ..." if len(foreign) > 3 else "")
            raise OutputRefused(
                f"{target} exists and was not written by vsopt (no {MARKER} marker; it holds "
                f"{len(entries)} {'entry' if len(entries) == 1 else 'entries'}: {shown}); "
                f"vsopt replaces only folders it wrote: {advice}"
            )
        return
    if not marker:
        raise OutputRefused(
            f"{target}: its {MARKER} marker is unreadable, so vsopt cannot tell what wrote it: {advice}"
        )
    if marker.get("command") != owner.kind:
        raise OutputRefused(
            f"{target} holds the output of `vsopt {marker.get('command')}` "
            f"({marker.get('source')}), not of `vsopt {owner.kind}`: {advice}"
        )
    # A study is written in place and its store knows cases by content: an edited study resumes.
    if owner.kind != "study" and marker.get("source") != owner.source and marker.get("config_hash") != owner.digest:
        raise OutputRefused(
            f"{target} holds the results of another config ({marker.get('source')}, content hash "
            f"{marker.get('config_hash')}), not of {owner.source} (hash {owner.digest}); give this "
            f"config its own name: (or --out), or add --force to replace them"
        )
    if isinstance(marker.get("files"), list):  # files put into vsopt's folder since: the user's
        known = {*marker["files"], *keep, MARKER}
        added = sorted(p.name for p in target.iterdir() if p.name not in known and not _OWN.fullmatch(p.name))
        if added:
            shown = ", ".join(added[:3]) + (", ..." if len(added) > 3 else "")
            raise OutputRefused(
                f"{target} holds {len(added)} {'entry' if len(added) == 1 else 'entries'} that vsopt "
                f"did not write ({shown}); move them elsewhere, or add --force to replace the folder"
            )


#: vsopt's own lock files and temporaries (those of a subfolder's writer lie inside a run folder).
_OWN = re.compile(r"\..+\.vsopt-(lock|tmp-[0-9a-f]{8}|old-[0-9a-f]{8})")


def _lock_path(target: Path) -> Path:
    return target.parent / f".{target.name}.vsopt-lock"


@contextmanager
def folder_lock(target: str | Path, wait: float = LOCK_WAIT_S):
    """Hold the exclusive lock of the output folder ``target`` (waiting up to ``wait`` s, then OutputBusy).

    An ``fcntl.flock`` on ``.<name>.vsopt-lock`` beside the folder: the kernel releases it when its
    holder dies, SIGKILL included, so a lock is never stale. The descriptor is not inherited by
    child processes.
    """
    target = Path(target).resolve()
    path = _lock_path(target)
    above = next((p for p in (target.parent, *target.parent.parents) if os.path.lexists(p)), None)
    if above is not None and not above.is_dir():
        raise OutputError(f"cannot write {target}: {above} is not a folder")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except OSError as exc:
        raise _os_error(exc, target) from None
    try:
        deadline = time.monotonic() + wait
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() >= deadline:
                    holder = os.pread(fd, 64, 0).decode(errors="replace").strip() or "?"
                    raise OutputBusy(
                        f"another vsopt process (pid {holder}) is writing {target} (lock {path}); "
                        "wait for it to finish or choose another --out"
                    ) from None
                time.sleep(0.05)
        with _quiet():
            os.ftruncate(fd, 0)
            os.pwrite(fd, str(os.getpid()).encode(), 0)
        yield path
    finally:
        os.close(fd)


def _debris(target: Path) -> tuple[dict, dict]:
    """This target's temporaries beside it: ({token: tmp}, {token: old})."""
    pattern = re.compile(re.escape(f".{target.name}.vsopt-") + r"(tmp|old)-([0-9a-f]{8})")
    found = {"tmp": {}, "old": {}}
    for p in target.parent.iterdir():
        m = pattern.fullmatch(p.name)
        if m:
            found[m.group(1)][m.group(2)] = p
    return found["tmp"], found["old"]


def recover(target: Path, keep: tuple[str, ...] = OTHER_COMMANDS) -> None:
    """Finish or undo a swap that a killed process left half done, and remove abandoned temporaries.

    Only call while holding the folder's lock: then no temporary belongs to a live writer.
    """
    tmps, olds = _debris(target)
    if not os.path.lexists(target) and olds:
        token = max(olds, key=lambda t: olds[t].stat().st_mtime)
        new = tmps.get(token)
        if new is not None and (new / MARKER).is_file():  # the new folder was complete: finish the swap
            _move_kept(olds[token], new, keep)
            os.rename(new, target)
            del tmps[token]
        else:  # put the old one back
            os.rename(olds.pop(token), target)
    for p in (*tmps.values(), *olds.values()):
        _remove(p)


def _move_kept(src: Path, dst: Path, keep: tuple[str, ...]) -> None:
    for name in keep:
        if (src / name).is_dir() and not os.path.lexists(dst / name):
            os.rename(src / name, dst / name)


def _remove(p: Path) -> None:
    if p.is_dir() and not p.is_symlink():
        shutil.rmtree(p, ignore_errors=True)
    else:
        with _quiet():
            os.unlink(p)


def prepare_output(
    target: str | Path, owner: Owner, force: bool = False, keep: tuple[str, ...] = OTHER_COMMANDS
) -> None:
    """Refuse early (before any computing) an output folder the writer would refuse at the end."""
    with folder_lock(target):
        recover(Path(target).resolve(), keep)
        check_replaceable(target, owner, force, keep)


@contextmanager
def atomic_directory(target: str | Path, owner: Owner, force: bool = False, keep: tuple[str, ...] = OTHER_COMMANDS):
    """Yield a fresh temporary folder; on success it replaces ``target`` whole (see the module docstring).

    Holds the folder's lock throughout. Refuses (:class:`OutputRefused`) a target that
    :func:`check_replaceable` refuses. On an exception the temporary folder is removed and ``target``
    is left as it was, so a failed run never leaves partial or mixed output; an OS error (a full
    disk) becomes an :class:`OutputError` naming the folder. Entries of the old folder named in
    ``keep`` (another command's output, e.g. ``sensitivity/``) move into the new one.
    """
    target = Path(target).resolve()
    with folder_lock(target), ExitStack() as kept:
        try:
            recover(target, keep)
            for name in keep if target.is_dir() else ():  # kept subfolders move with the swap: hold, repair
                if (target / name).is_dir() or any(_debris(target / name)):
                    kept.enter_context(folder_lock(target / name))
                    recover(target / name, ())
        except OSError as exc:
            raise _os_error(exc, target) from None
        check_replaceable(target, owner, force, keep)
        token, tmp = _new_folder(target)
        try:
            yield tmp
            write_atomic(tmp / MARKER, owner.marker(os.listdir(tmp)))  # last: a tmp with a marker is complete
        except BaseException as exc:
            shutil.rmtree(tmp, ignore_errors=True)
            if isinstance(exc, OSError):
                raise _os_error(exc, target, _UNCHANGED) from None
            raise
        old = target.with_name(f".{target.name}.vsopt-old-{token}")
        moved = False
        try:
            if os.path.lexists(target):
                os.rename(target, old)
                moved = True
            _move_kept(old, tmp, keep)
            os.rename(tmp, target)
        except OSError as exc:
            if moved and not os.path.lexists(target):
                _move_kept(tmp, old, keep)
                os.rename(old, target)
            shutil.rmtree(tmp, ignore_errors=True)
            raise _os_error(exc, target, _UNCHANGED) from None
        if moved:
            _remove(old)


@contextmanager
def study_folder(target: str | Path, owner: Owner, force: bool = False):
    """Hold a study's output folder for its whole run: locked, checked, marked; written in place.

    A second study on the same folder is refused at once (:class:`OutputBusy`): it would run every
    case again. Partial files of an earlier, killed report write are removed.
    """
    target = Path(target).resolve()
    with folder_lock(target, wait=0.0):
        check_replaceable(target, owner, force, keep=())
        try:
            target.mkdir(parents=True, exist_ok=True)
            for p in target.iterdir():
                if re.fullmatch(r"\..+" + re.escape(_PART) + r"[0-9a-f]{8}", p.name):
                    _remove(p)
        except OSError as exc:
            raise _os_error(exc, target) from None
        write_atomic(target / MARKER, owner.marker())
        yield target


_UNCHANGED = "; the previous results are unchanged"


def _new_folder(target: Path) -> tuple[str, Path]:
    while True:
        token = secrets.token_hex(4)
        tmp = target.with_name(f".{target.name}.vsopt-tmp-{token}")
        try:
            os.mkdir(tmp, 0o777)  # the umask applies, as for any folder the user makes
            return token, tmp
        except FileExistsError:
            continue
        except OSError as exc:
            raise _os_error(exc, target) from None


def _os_error(exc: OSError, target: Path, note: str = "") -> OutputError:
    where = f" ({exc.filename})" if exc.filename and str(exc.filename) != str(target) else ""
    return OutputError(f"cannot write {target}: {exc.strerror or exc}{where}{note}")


@contextmanager
def _quiet():
    try:
        yield
    except OSError:
        pass
