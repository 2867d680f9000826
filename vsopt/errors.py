"""Exceptions that the CLI turns into clean messages and exit codes."""


class VsoptError(Exception):
    """Base of the errors a user can cause or meet; the CLI prints them without a traceback."""

    exit_code = 1


class ConfigError(VsoptError):
    """A configuration that cannot be used; names the key, the value and what was expected."""

    exit_code = 2

    def __init__(self, source: str, problems: list[str]):
        self.source = source
        self.problems = list(problems)
        super().__init__(f"invalid configuration {source}:\n" + "\n".join(f"  - {p}" for p in self.problems))


class FileExistsRefused(VsoptError):
    """A file the command would create exists already; it is the user's, and left as it is."""

    exit_code = 2


class SimulationError(VsoptError):
    """An integration that failed or diverged."""


class OptimizationError(VsoptError):
    """An optimization that did not converge or is infeasible; nothing is reported as optimized."""


class MissingExtraError(VsoptError):
    """An optional dependency is not installed; names the extra that installs it."""

    exit_code = 2
