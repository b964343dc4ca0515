"""Installed distributions without pip: a ``.dist-info`` folder (METADATA, entry_points.txt) and a plugin
package written to a folder on ``sys.path``, which :mod:`importlib.metadata` finds as it finds any
installed distribution (the entry points specification reads the same files). Fast enough for the
default run; the pip-installed throwaways of :mod:`.installed` cover real installs."""

from __future__ import annotations

import textwrap
from pathlib import Path

#: a component module for the fake plugins: one thermal one-port, its class name filled in
COMPONENT = '''
import sympy
from bondflow import Component, Param, Power, State


class {name}(Component):
    """A throwaway heat capacity.

    Ports: port (thermal).
    Parameters: c [J/K] heat capacity; T0 [K] temperature at S = 0.
    States: S [J/K] entropy.
    Effects: none.
    Equations: S' = port.f; port.e = T0 exp(S/c).
    """

    ports = (Power("port", "thermal"),)
    parameters = (Param("c", "{c_unit}", 10.0, "heat capacity", bounds=">0"), Param("T0", "K", 300.0, "T at S = 0"))
    states = (State("S", "J/K", 0.0, "entropy"),)

    def equations(self, s):
        return [s.der(s.S) - s.port.f, s.port.e - s.T0 * sympy.exp(s.S / s.c)]

    def energy(self, s):
        return s.c * s.T0 * sympy.exp(s.S / s.c)
'''

HOOK = '''
import pathlib, os
marker = os.environ.get("FAKEDIST_MARKER")
if marker:
    pathlib.Path(marker, "{module}").write_text("imported")
from bondflow.hookspecs import hookimpl


@hookimpl
def bondflow_register(register):
{body}
'''


def fake_dist(root: Path, dist: str, module: str, short: str, components: dict[str, str] | None = None,
              version: str = "1.0.0", api: str | None = ">=1.0,<2", requires: str = "bondflow",
              legacy: bool = False, c_unit: str = "J/K", extra_hook: str = "") -> Path:
    """Write distribution ``dist`` (plugin module ``module.plugin``, short name ``short``) into ``root``.

    ``components``: registered name -> class name, each class a throwaway heat capacity in
    ``module.parts`` named by its entry point (``module.parts:Class``); ``legacy``: entry points that name
    the plugin module and a hook that registers the classes (the older form). ``api``: the range the hook
    declares (None: none). ``requires``: its Requires-Dist on bondflow."""
    components = components or {}
    pkg = root / module
    pkg.mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "parts.py").write_text("".join(COMPONENT.format(name=c, c_unit=c_unit) for c in dict.fromkeys(components.values())))
    body = []
    if api is not None:
        body.append(f"    register.api({api!r})")
    if legacy:
        body.append("    from . import parts")
        body += [f"    register.component(parts.{c}, {n!r})" for n, c in components.items()]
    body += [f"    {line}" for line in textwrap.dedent(extra_hook).splitlines() if line.strip()]
    (pkg / "plugin.py").write_text(HOOK.format(module=module, body="\n".join(body) or "    pass"))
    info = root / f"{module}-{version}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {dist}\nVersion: {version}\n"
                                   + (f"Requires-Dist: {requires}\n" if requires else ""))
    target = (lambda c: f"{module}.plugin") if legacy else (lambda c: f"{module}.parts:{c}")
    eps = f"[bondflow]\n{short} = {module}.plugin\n\n[bondflow.components]\n" + \
        "".join(f"{n} = {target(c)}\n" for n, c in components.items())
    (info / "entry_points.txt").write_text(eps)
    return root
