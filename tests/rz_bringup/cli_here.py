"""The ``rz`` command run in this process: for the tests of the commands that start no node."""

from __future__ import annotations

import subprocess


def rz_here(*args: str) -> subprocess.CompletedProcess[str]:
    """``rz ARGS`` through the command's entry point in this process, for the commands that start no node
    (analyze, report, bag, db, check-params): what the console script runs, without its start-up."""
    import contextlib
    import io

    from rz_bringup.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse refusing the arguments
            code = int(exc.code or 0)
    return subprocess.CompletedProcess(["rz", *args], code, out.getvalue(), err.getvalue())
