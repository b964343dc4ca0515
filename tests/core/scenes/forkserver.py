"""A process that has imported bondflow and forks a ``bondflow`` command on request, for tests that kill or signal
runs at chosen moments (a fresh interpreter per run would spend ~1 s importing before every kill).

``with ForkServer() as fs: pid = fs.start(argv, log)`` forks a child that runs ``bondflow.cli.main(argv)``
with its stdout and stderr in the file ``log``; ``fs.wait(pid)`` returns how it ended: ``("exit", code)`` or
``("signal", number)``. ``kill_before=k`` makes the child SIGKILL itself just before its k-th file-system
operation that creates, renames or removes a file or directory (``ops_log=path`` writes each operation it
makes, one a line: how many there are in a whole run); ``signal_before=(k, signum)`` sends it the signal
instead (a SIGTERM at a chosen step); ``flush_rows`` sets
:data:`bondflow.scenes.run.FLUSH_ROWS` in the child (more, smaller flushes).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]

SERVER = r'''
import builtins, json, os, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)
# (as in a terminal: a server started under nohup, or by a CI runner that ignores SIGHUP, would pass the
# ignored disposition on, and bondflow leaves an ignored signal ignored)
signal.signal(signal.SIGTERM, signal.SIG_DFL)
signal.signal(signal.SIGHUP, signal.SIG_DFL)
import numpy
import bondflow.cli, bondflow.scenes, bondflow.scenes.run
try:  # (the plot's import, once here rather than in every child)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot
except ImportError:
    pass
for path in sys.argv[1:]:  # warm up: the components' kernels are derived once, here, not in every child
    bondflow.scenes.load(path).compile()
print(json.dumps({"ready": os.getpid()}), flush=True)


def hook(kill_before, ops_log, signal_before):
    count = [0]
    log = open(ops_log, "a") if ops_log else None

    def step(what, *args):
        count[0] += 1
        if log is not None:
            log.write(f"{count[0]} {what} {' '.join(map(str, args))}\n")
            log.flush()
        if kill_before is not None and count[0] == kill_before:
            os.kill(os.getpid(), signal.SIGKILL)
        if signal_before is not None and count[0] == signal_before[0]:
            os.kill(os.getpid(), signal_before[1])

    def wrap(name, mod):
        real = getattr(mod, name)

        def f(*a, **k):
            step(name, *a[:2])
            return real(*a, **k)
        setattr(mod, name, f)

    for name in ("replace", "rename", "unlink", "mkdir", "rmdir"):
        wrap(name, os)
    real_open = builtins.open

    def opening(file, mode="r", *a, **k):
        if any(c in mode for c in "wax"):
            step("open", file, mode)
        return real_open(file, mode, *a, **k)
    builtins.open = opening


for line in sys.stdin:
    cmd = json.loads(line)
    pid = os.fork()
    if pid == 0:
        fd = os.open(cmd["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
        os.dup2(fd, 1)
        os.dup2(fd, 2)
        os.chdir(cmd.get("cwd") or os.getcwd())
        if cmd.get("flush_rows"):
            bondflow.scenes.run.FLUSH_ROWS = cmd["flush_rows"]
        if cmd.get("kill_before") is not None or cmd.get("ops_log") or cmd.get("signal_before"):
            hook(cmd.get("kill_before"), cmd.get("ops_log"), cmd.get("signal_before"))
        code = 3
        try:
            code = bondflow.cli.main(cmd["argv"])
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    print(json.dumps({"pid": pid}), flush=True)
    _, status = os.waitpid(pid, 0)
    how = ["signal", os.WTERMSIG(status)] if os.WIFSIGNALED(status) else ["exit", os.WEXITSTATUS(status)]
    print(json.dumps({"done": pid, "how": how}), flush=True)
'''


class ForkServer:
    """See the module docstring. ``warm``: scene files the server compiles once before it forks."""

    def __init__(self, warm: list[str | Path] = ()):
        env = dict(os.environ)
        env["PYTHONPATH"] = str(ROOT / "core") + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env["OPENBLAS_NUM_THREADS"] = "1"  # (a forked child must not wait on its parent's BLAS threads)
        self.proc = subprocess.Popen([sys.executable, "-c", SERVER, *map(str, warm)], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, text=True, env=env)
        ready = json.loads(self.proc.stdout.readline())
        assert "ready" in ready, ready
        self._pending: dict[int, bool] = {}

    def start(self, argv: list[str], log: Path, *, cwd: Path | None = None, kill_before: int | None = None,
              ops_log: Path | None = None, flush_rows: int | None = None,
              signal_before: tuple[int, int] | None = None) -> int:
        cmd = {"argv": [str(a) for a in argv], "log": str(log), "cwd": str(cwd) if cwd else None,
               "kill_before": kill_before, "ops_log": str(ops_log) if ops_log else None, "flush_rows": flush_rows,
               "signal_before": list(signal_before) if signal_before else None}
        self.proc.stdin.write(json.dumps(cmd) + "\n")
        self.proc.stdin.flush()
        return int(json.loads(self.proc.stdout.readline())["pid"])

    def wait(self, pid: int) -> tuple[str, int]:
        done = json.loads(self.proc.stdout.readline())
        assert done["done"] == pid, done
        return done["how"][0], int(done["how"][1])

    def run(self, argv: list[str], log: Path, **kw) -> tuple[str, int]:
        return self.wait(self.start(argv, log, **kw))

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=30)

    def __enter__(self) -> ForkServer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
