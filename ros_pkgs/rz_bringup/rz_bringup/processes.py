"""Run the nodes of a launch file as child processes, and stop them the way ``ros2 launch`` does.

Shutdown escalates like launch's ``ExecuteProcess``: SIGINT to every running child,
then SIGTERM to those still running after ``sigint_timeout``, then SIGKILL to those
still running after ``sigterm_timeout`` more.  Each child is reported with its
return code and the last step it needed::

    with ProcessGroup(logs_dir=Path("out/logs")) as group:
        group.start(parse_launch(path, {}, find_package_share))
        group.wait(timeout=60.0)
    # leaving the block always shuts the group down

Children share the parent's process group, so a Ctrl-C in a terminal reaches
them too, as under ``ros2 launch``.  ``PYTHONUNBUFFERED=1`` is set unless the
environment sets it, as launch does, so Python nodes' logs are not held back.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, TYPE_CHECKING, Literal, NamedTuple

from rz_bringup.packages import command_for

if TYPE_CHECKING:
    from types import TracebackType

    from rz_bringup.launch_yaml import NodeSpec

__all__ = ["ExitStatus", "ProcessGroup", "ProcessGroupError", "failed_nodes", "log_file_name", "supervise"]

Ending = Literal["exited", "sigint", "sigterm", "sigkill"]
_KILL_REAP_TIMEOUT = 10.0


class ProcessGroupError(RuntimeError):
    """The group cannot start (duplicate node, failed exec) or is used out of order."""


class ExitStatus(NamedTuple):
    """How a child ended.

    Attributes:
        returncode: The exit code, ``-signum`` if a signal killed it, or None if even
            SIGKILL did not reap it in time.
        how: ``exited`` if it ended before shutdown signalled it, else the last signal
            it was sent: ``sigint``, ``sigterm`` or ``sigkill``.
    """

    returncode: int | None
    how: Ending


def log_file_name(spec: NodeSpec) -> str:
    """``<namespace>_<name>.log``, slashes as ``_``: ``/fl/sim/observer`` -> ``fl_sim_observer.log``."""
    return spec.fqn.strip("/").replace("/", "_") + ".log"


@dataclass
class _Child:
    key: str
    process: subprocess.Popen[bytes]
    log: IO[bytes] | None
    log_path: Path | None
    how: Ending = "exited"


class ProcessGroup:
    """Child processes for a set of nodes, keyed by fully qualified node name.

    Args:
        logs_dir: If given, each child's stdout and stderr go to
            ``logs_dir/<namespace>_<name>.log`` (see :func:`log_file_name`);
            otherwise they are inherited from this process.
        env: Environment of the children; defaults to this process's environment.
        command: Turns a spec into a command line; defaults to
            :func:`rz_bringup.packages.command_for`.
        sigint_timeout: Default seconds between SIGINT and SIGTERM in :meth:`shutdown`
            (and so when leaving the ``with`` block); ``ros2 launch`` uses 5.
        sigterm_timeout: Default seconds between SIGTERM and SIGKILL; ``ros2 launch`` uses 5.
    """

    def __init__(
        self,
        logs_dir: str | os.PathLike[str] | None = None,
        *,
        env: Mapping[str, str] | None = None,
        command: Callable[[NodeSpec], Sequence[str]] = command_for,
        sigint_timeout: float = 5.0,
        sigterm_timeout: float = 5.0,
    ) -> None:
        self._timeouts = (sigint_timeout, sigterm_timeout)
        self._logs_dir = None if logs_dir is None else Path(logs_dir)
        self._env = dict(os.environ if env is None else env)
        self._env.setdefault("PYTHONUNBUFFERED", "1")
        self._command = command
        self._children: dict[str, _Child] = {}
        self._started = False
        self._result: dict[str, ExitStatus] | None = None

    def __enter__(self) -> ProcessGroup:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.shutdown()

    @property
    def names(self) -> list[str]:
        """Fully qualified names of the children, in start order."""
        return list(self._children)

    def pid(self, name: str) -> int:
        """Process id of a child."""
        return self._child(name).process.pid

    def log_path(self, name: str) -> Path | None:
        """The log file of a child, or None when output is inherited."""
        return self._child(name).log_path

    def _child(self, name: str) -> _Child:
        try:
            return self._children[name]
        except KeyError:
            raise ProcessGroupError(f"no child named {name!r}; children: {', '.join(self._children)}") from None

    def start(self, specs: Iterable[NodeSpec]) -> None:
        """Start every node at once.

        Raises:
            ProcessGroupError: Called twice or after shutdown; two nodes share a fully
                qualified name or a log file; or a child cannot be started (the ones
                already started are shut down first).
            LaunchError: The command builder knows no module for a node; nothing is started.
        """
        if self._started or self._result is not None:
            raise ProcessGroupError("start() may be called once, before shutdown()")
        keys: dict[str, NodeSpec] = {}
        logs: set[str] = set()
        for spec in specs:
            if spec.fqn in keys:
                raise ProcessGroupError(f"two nodes are named {spec.fqn!r} ({spec.pkg}/{spec.executable} and "
                                        f"{keys[spec.fqn].pkg}/{keys[spec.fqn].executable}); give them distinct "
                                        "names or namespaces")
            if log_file_name(spec) in logs:
                raise ProcessGroupError(f"node {spec.fqn!r} would share the log file {log_file_name(spec)!r}")
            keys[spec.fqn] = spec
            logs.add(log_file_name(spec))
        # Every command line first: an unknown executable fails before anything runs.
        commands = {key: list(self._command(spec)) for key, spec in keys.items()}
        self._started = True
        if self._logs_dir is not None:
            self._logs_dir.mkdir(parents=True, exist_ok=True)
        for key, spec in keys.items():
            try:
                self._spawn(key, spec, commands[key])
            except (OSError, ValueError) as exc:
                self.shutdown()
                raise ProcessGroupError(f"cannot start node {key!r}: {exc}") from exc

    def _spawn(self, key: str, spec: NodeSpec, cmd: list[str]) -> None:
        log_path = None if self._logs_dir is None else self._logs_dir / log_file_name(spec)
        log = None if log_path is None else open(log_path, "wb")  # noqa: SIM115 - closed in shutdown()
        try:
            process = subprocess.Popen(
                cmd,
                env=self._env,
                stdin=subprocess.DEVNULL,
                stdout=log,
                stderr=None if log is None else subprocess.STDOUT,
            )
        except BaseException:
            if log is not None:
                log.close()
            raise
        self._children[key] = _Child(key, process, log, log_path)

    def poll(self) -> dict[str, int | None]:
        """Return code of each child, None while it runs."""
        return {key: child.process.poll() for key, child in self._children.items()}

    def wait(self, timeout: float | None = None) -> dict[str, int | None]:
        """Wait until every child has exited, or ``timeout`` seconds have passed; then :meth:`poll`."""
        self._wait_all(self._children.values(), timeout)
        return self.poll()

    @staticmethod
    def _wait_all(children: Iterable[_Child], timeout: float | None) -> None:
        deadline = None if timeout is None else time.monotonic() + timeout
        for child in children:
            remaining = None if deadline is None else max(0.0, deadline - time.monotonic())
            try:
                child.process.wait(remaining)
            except subprocess.TimeoutExpired:
                return

    def _signal(self, how: Ending, signum: signal.Signals) -> list[_Child]:
        running = [child for child in self._children.values() if child.process.poll() is None]
        for child in running:
            child.how = how
            with contextlib.suppress(ProcessLookupError):  # exited between poll and signal
                child.process.send_signal(signum)
        return running

    def shutdown(self, sigint_timeout: float | None = None,
                 sigterm_timeout: float | None = None) -> dict[str, ExitStatus]:
        """Stop every child: SIGINT, then SIGTERM after ``sigint_timeout``, then SIGKILL after ``sigterm_timeout``.

        Safe to call more than once: later calls send nothing and return the first result.

        Args:
            sigint_timeout: Seconds to wait after SIGINT; None for the group's default (5 unless set).
            sigterm_timeout: Seconds to wait after SIGTERM; None for the group's default (5 unless set).

        Returns:
            Fully qualified node name -> :class:`ExitStatus` ``(returncode, how)``.
        """
        if self._result is not None:
            return dict(self._result)
        sigint_timeout = self._timeouts[0] if sigint_timeout is None else sigint_timeout
        sigterm_timeout = self._timeouts[1] if sigterm_timeout is None else sigterm_timeout
        try:
            self._wait_all(self._signal("sigint", signal.SIGINT), sigint_timeout)
            self._wait_all(self._signal("sigterm", signal.SIGTERM), sigterm_timeout)
            self._wait_all(self._signal("sigkill", signal.SIGKILL), _KILL_REAP_TIMEOUT)
        finally:
            for child in self._children.values():
                if child.log is not None:
                    child.log.close()
        self._result = {key: ExitStatus(child.process.poll(), child.how) for key, child in self._children.items()}
        return dict(self._result)


def supervise(group: ProcessGroup, specs: Sequence[NodeSpec], finished: Callable[[dict[str, int | None]], bool],
              wait: Callable[[float], object], close: Callable[[], object]) -> tuple[dict[str, ExitStatus], int | None]:
    """Run ``specs`` in ``group`` until SIGINT or SIGTERM, or until ``finished(group.poll())``; then stop them.

    ``wait(seconds)`` paces the loop (a live status listener's wait, which also prints), and
    ``close()`` ends it before the shutdown; the previous signal handlers are restored after.

    Returns:
        (each child's ending, the signal that stopped the run or None).
    """
    stop: dict[str, int | None] = {"signal": None}

    def request_stop(signum: int, frame: object) -> None:
        stop["signal"] = signum

    previous = {s: signal.signal(s, request_stop) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        group.start(specs)
        while stop["signal"] is None and not finished(group.poll()):
            wait(0.1)
    finally:
        close()
        endings = group.shutdown()
        for s, handler in previous.items():
            signal.signal(s, handler)
    return endings, stop["signal"]


def failed_nodes(endings: Mapping[str, ExitStatus]) -> dict[str, ExitStatus]:
    """The children that failed: exited by themselves with an error, or a recorder that did not end cleanly."""
    return {n: e for n, e in endings.items()
            if e.returncode not in (0, None) and (e.how == "exited" or n.endswith("/recorder"))}
