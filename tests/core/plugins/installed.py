"""Throwaway plugin distributions, built and pip-installed into a venv made for the test session.

The venv is created with ``--system-site-packages`` and a ``.pth`` file that adds the running
interpreter's import path, so it sees bondflow and its dependencies as the tests do, while the
throwaway plugins are installed into it alone and never into the developer's environment. Checks run
in subprocesses of the venv's interpreter (``run_py``).
"""

from __future__ import annotations

import json
import os
import site
import subprocess
import sys
import textwrap
from pathlib import Path

import bondflow

CORE_SRC = str(Path(bondflow.__file__).resolve().parent.parent)

COMPONENT_SRC = '''
import bondflow
from bondflow import Param, Power, State
from bondflow.hookspecs import hookimpl


class {name}(bondflow.Component):
    """Throwaway heat capacity.

    Ports: port (thermal).
    Parameters: Cth.
    States: S (entropy).
    Effects: none.
    Equations: S' = f, e = T0 + S/Cth.
    """

    ports = (Power("port", "thermal"),)
    parameters = (Param("Cth", "W/K**2*s", 2.0, "entropy capacity"), Param("T0", "K", 300.0, "reference"))
    states = (State("S", "W/K*s", 0.0, "entropy"),)

    def equations(self, s):
        return [s.der(s.S) - s.port.f, s.port.e - s.T0 - s.S / s.Cth]
'''


#: a PEP 517 build backend in 40 lines, shipped inside each throwaway project (``backend-path``), so
#: building the wheel needs neither network nor setuptools/wheel; pip installs the wheel as any other
BACKEND = '''
import base64, hashlib, json, os, zipfile

def _meta():
    with open("twmeta.json") as f:
        return json.load(f)

def _files(m):
    di = f"{m['module']}-{m['version']}.dist-info"
    out = {}
    for root, _, names in os.walk(os.path.join("src", m["module"])):
        for n in names:
            if n.endswith(".py"):
                full = os.path.join(root, n)
                out[os.path.relpath(full, "src").replace(os.sep, "/")] = open(full, "rb").read()
    eps = "".join(f"[{g}]\\n" + "".join(f"{k} = {v}\\n" for k, v in items.items()) + "\\n"
                  for g, items in m["entry_points"].items())
    out[f"{di}/METADATA"] = (f"Metadata-Version: 2.1\\nName: {m['name']}\\nVersion: {m['version']}\\n"
                             f"Requires-Dist: bondflow\\n").encode()
    out[f"{di}/WHEEL"] = b"Wheel-Version: 1.0\\nGenerator: twbackend\\nRoot-Is-Purelib: true\\nTag: py3-none-any\\n"
    out[f"{di}/entry_points.txt"] = eps.encode()
    return di, out

def get_requires_for_build_wheel(config_settings=None):
    return []

def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    m = _meta()
    di, files = _files(m)
    name = f"{m['module']}-{m['version']}-py3-none-any.whl"
    record = []
    with zipfile.ZipFile(os.path.join(wheel_directory, name), "w") as z:
        for path, data in files.items():
            z.writestr(path, data)
            h = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
            record.append(f"{path},sha256={h},{len(data)}")
        record.append(f"{di}/RECORD,,")
        z.writestr(f"{di}/RECORD", "\\n".join(record) + "\\n")
    return name
'''


def project(root: Path, dist: str, module: str, ep_name: str, names: list[str], body: str,
            version: str = "1.0.0", domains: tuple[str, ...] = ()) -> Path:
    """Write a project ``dist`` with plugin module ``module`` into ``root/dist``."""
    d = root / dist
    pkg = d / "src" / module
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text(f'"""{dist} (throwaway test plugin)."""\n')
    (pkg / "plugin.py").write_text(textwrap.dedent(body))
    eps = {"bondflow": {ep_name: f"{module}.plugin"},
           "bondflow.components": {n: f"{module}.plugin:{n}" for n in names}}
    if domains:
        eps["bondflow.domains"] = {n: f"{module}.plugin" for n in domains}
    (d / "twmeta.json").write_text(json.dumps(dict(name=dist, version=version, module=module, entry_points=eps)))
    (d / "twbackend.py").write_text(BACKEND)
    (d / "pyproject.toml").write_text(
        '[build-system]\nrequires = []\nbuild-backend = "twbackend"\nbackend-path = ["."]\n')
    return d


def throwaway_projects(root: Path) -> list[Path]:
    good = COMPONENT_SRC.format(name="TwCapacity") + '''

class TwConductance(bondflow.Component):
    """Throwaway thermal conductance between ports a and b.

    Ports: a, b (thermal).
    Parameters: G.
    States: none.
    Effects: none.
    Equations: a.f + b.f = 0 ... (entropy is produced: not power conserving, test only).
    """

    ports = (Power("a", "thermal"), Power("b", "thermal"))
    parameters = (Param("G", "W/K**2", 0.5, "entropy conductance"),)

    def equations(self, s):
        return [s.a.f + s.b.f, s.a.f - s.G * (s.a.e - s.b.e)]


@hookimpl
def bondflow_register(register):
    register.api(">=1.0,<2")
    register.component(TwCapacity)
    register.component(TwConductance)
    register.domain(bondflow.Domain("twheat", ("temperature",), ("K",), ("entropy flow",), ("W/K",)))
'''
    other = COMPONENT_SRC.format(name="TwOther") + '''

@hookimpl
def bondflow_register(register):
    register.api(">=1.0,<2")
    register.component(TwOther)
'''
    broken_import = '''
import bondflow
import twthrowaway_missing_dependency  # not installed: the import fails

from bondflow.hookspecs import hookimpl


@hookimpl
def bondflow_register(register):
    pass
'''
    broken_register = COMPONENT_SRC.format(name="TwBadReg") + '''

@hookimpl
def bondflow_register(register):
    register.api(">=1.0,<2")
    register.component(TwBadReg)
    raise RuntimeError("TwBadReg refuses to register")
'''

    def clash(name):
        return COMPONENT_SRC.format(name="TwClash") + COMPONENT_SRC.format(name=f"TwOnly{name}") + f'''

@hookimpl
def bondflow_register(register):
    register.api(">=1.0,<2")
    register.component(TwClash)
    register.component(TwOnly{name})
'''
    return [
        project(root, "bondflow-twgood", "bondflow_twgood", "twgood", ["TwCapacity", "TwConductance"], good,
                "1.2.3", domains=("twheat",)),
        project(root, "bondflow-twother", "bondflow_twother", "twother", ["TwOther"], other, "0.4.0"),
        project(root, "bondflow-twbroken", "bondflow_twbroken", "twbroken", ["TwBroken"], broken_import, "0.0.1"),
        project(root, "bondflow-twbadreg", "bondflow_twbadreg", "twbadreg", ["TwBadReg"], broken_register, "0.0.2"),
        project(root, "bondflow-twclasha", "bondflow_twclasha", "twclasha", ["TwClash", "TwOnlyA"], clash("A"),
                "2.0.0"),
        project(root, "bondflow-twclashb", "bondflow_twclashb", "twclashb", ["TwClash", "TwOnlyB"], clash("B"),
                "3.1.0"),
    ]


class Venv:
    """A venv of the test session that sees the running environment, with throwaway plugins installed."""

    def __init__(self, path: Path):
        self.path = path
        subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", "--without-pip", str(path)],
                       check=True, capture_output=True)
        self.python = str(path / ("Scripts/python.exe" if os.name == "nt" else "bin/python"))
        purelib = subprocess.run([self.python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                                 check=True, capture_output=True, text=True).stdout.strip()
        self.site = Path(purelib)
        # the outer environment's site directories (a nox or tox venv is not the "system" of this venv);
        # added with site.addsitedir so their own .pth files (editable installs) are processed too
        outer = [p for p in [*site.getsitepackages(), site.getusersitepackages()]
                 if p and Path(p).is_dir() and Path(p).resolve() != self.site.resolve()]
        (self.site / "_bondflow_outer_env.pth").write_text(
            # (no comprehension: a .pth line runs in exec, where a comprehension does not see ``site``)
            f"import site; list(map(site.addsitedir, {list(dict.fromkeys(outer))!r}))\n")

    def env(self, **extra: str) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items() if not k.startswith("BONDFLOW_")}
        env["PYTHONPATH"] = os.pathsep.join([CORE_SRC, env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
        env.update(extra)
        return env

    def pip_install(self, *projects: Path) -> None:
        cmd = [self.python, "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index",
               "--disable-pip-version-check", "-q", *map(str, projects)]
        r = subprocess.run(cmd, capture_output=True, text=True, env=self.env())
        if r.returncode:
            raise RuntimeError(f"pip install of {[p.name for p in projects]} failed:\n{r.stdout}\n{r.stderr}")

    def run_py(self, code: str, **env: str) -> dict:
        """Run ``code`` in the venv; it must print one JSON object as its last line."""
        r = subprocess.run([self.python, "-c", textwrap.dedent(code)], capture_output=True, text=True,
                           env=self.env(**env), timeout=300)
        if r.returncode:
            raise AssertionError(f"subprocess failed ({r.returncode}):\n{r.stdout}\n{r.stderr}")
        return json.loads(r.stdout.strip().splitlines()[-1])

    def run_cli(self, *args: str, **env: str) -> subprocess.CompletedProcess:
        code = "import sys; from bondflow.cli import main; sys.exit(main(sys.argv[1:]))"
        return subprocess.run([self.python, "-c", code, *args], capture_output=True, text=True,
                              env=self.env(**env), timeout=300)
