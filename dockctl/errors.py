"""The one exception family of dockctl; only the CLI turns these into exit codes."""

from __future__ import annotations

from typing import Any

# the exit codes of the command, which the API's results report too (RunResult.exit_code)
EXIT_OK, EXIT_EXPECTATION, EXIT_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130


class DockctlError(Exception):
    """A problem the user can act on; the message says what and where."""


class ScenarioError(DockctlError):
    """Bad scenario or campaign input: one located line per problem, all problems at once."""

    def __init__(self, problems: list[str]):
        self.problems = problems
        super().__init__("\n".join(problems))


class CaseError(DockctlError):
    """A case a search ran ended in error (its controller's, or its worker died): the search
    cannot go on, and exits 3, as a run with a case in error does."""


class LogError(DockctlError):
    """An MCAP log could not be written or read."""


def printable(text: str) -> str:
    """text with every character that would act on a terminal (escape sequences, newlines,
    carriage returns, bidirectional overrides) written as its Python escape: a value from a
    file cannot move the cursor, recolour the terminal or forge another message line."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode() for c in text)


def exit_code(summary: Any) -> int:
    """A run's exit code from its summary, the worst of: a case in error (3), a log that could
    not be written (2), an expectation that failed (1)."""
    agg = summary["aggregate"]
    return max(
        EXIT_INTERNAL * bool(agg["outcomes"].get("error")),
        EXIT_INPUT * bool(agg["log_errors"]),
        EXIT_EXPECTATION * any(not e["ok"] for e in summary["expectations"]),
    )
