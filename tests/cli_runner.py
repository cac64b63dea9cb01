"""The ``roadss`` command run in the test's own process, its output captured.

A subprocess (``python -m roadss.cli``) spends about 3 s importing NumPy, SciPy, python-control
and scikit-learn before it reads its first argument; run in-process, the command's tests cost
what the command does. The entry point itself (``python -m roadss.cli``) is tested in a
subprocess where that matters (tests/test_cli.py).
"""

import contextlib
import dataclasses
import io
import os

from roadss.cli import main


@dataclasses.dataclass(frozen=True)
class CommandResult:
    """What a command did: its exit status and what it wrote to stdout and stderr."""

    returncode: int
    stdout: str
    stderr: str


def run(*args, cwd=None) -> CommandResult:
    """Run ``roadss *args`` as the command line would (in directory ``cwd`` when given).

    Exit statuses are those of ``python -m roadss.cli``: argparse's refusals (its
    ``SystemExit``) give their status, a handler's return value its own.
    """
    stdout, stderr = io.StringIO(), io.StringIO()
    here = os.getcwd()
    try:
        if cwd is not None:
            os.chdir(cwd)
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            try:
                status = main([str(a) for a in args])
            except SystemExit as exc:
                status = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
    finally:
        os.chdir(here)
    return CommandResult(status, stdout.getvalue(), stderr.getvalue())
