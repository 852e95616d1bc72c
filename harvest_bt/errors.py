"""The exceptions of harvest_bt, in two families.

``ConfigError``: bad input found at load time (a tree, profile, scenario or ``--set``); the file must
change. It carries every ``Problem`` found in one pass, each with its YAML location, and the CLI
prints them as ``FILE:LINE:COL: message`` and exits with code 2.

``RuntimeFault``: a driver, sensor or model failed while the robot was running; the runtime stops the
robot safely and the CLI exits with code 3 after one line of explanation.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, order=True)
class Location:
    """A position in a source file; line and column count from 1, as editors show them."""

    file: str
    line: int = 0
    col: int = 0

    def __str__(self) -> str:
        if self.line <= 0:
            return self.file
        return f"{self.file}:{self.line}:{self.col}"


@dataclass(frozen=True)
class Problem:
    """One thing wrong with an input, where it is and what is wrong."""

    location: Location
    message: str

    def __str__(self) -> str:
        return f"{self.location}: {self.message}"


class HarvestBTError(Exception):
    """Base of every error harvest_bt raises on purpose."""


class ConfigError(HarvestBTError):
    """One or more problems in the input, found before anything moves."""

    def __init__(self, problems: list[Problem] | Problem) -> None:
        self.problems = [problems] if isinstance(problems, Problem) else sorted(problems, key=_order)
        super().__init__("\n".join(str(p) for p in self.problems))


def _order(problem: Problem) -> tuple[str, int, int, str]:
    loc = problem.location
    return (loc.file, loc.line, loc.col, problem.message)


class DependencyMissing(ConfigError):
    """A driver or leaf needs an optional package that is not installed."""

    def __init__(self, location: Location, what: str, package: str) -> None:
        super().__init__(Problem(location, f"{what} needs the package '{package}': pip install {package}"))


class RuntimeFault(HarvestBTError):
    """A driver, sensor or model failed at run time; the robot is stopped safely."""
