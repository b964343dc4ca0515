"""The plugin manager: discovery, then policy, then loading.

A plugin is a distribution with

* one entry point in the group ``bondflow``: its *name* is the plugin's short name (an alias), its
  *value* the plugin module, which implements the hooks of :mod:`bondflow.hookspecs`;
* one entry point per component in ``bondflow.components``: the *name* is the component's registered name
  and the *value* what it loads, ``module:Class`` (entry points specification,
  https://packaging.python.org/en/latest/specifications/entry-points/);
* optionally one entry point per domain it adds, in ``bondflow.domains`` (value: the plugin module).

The module reads top to bottom in that order:

1. **Discovery** reads those entry points from the installed distributions' metadata
   (:func:`importlib.metadata.entry_points`) and imports nothing; the core's own components come from
   :data:`bondflow.builtins.ENTRY_POINTS`, the same form.
2. **Policy** decides what may be used, still without importing. A plugin is identified by its
   distribution; its short name is an alias. ``BONDFLOW_PLUGINS`` (use only these) and
   ``BONDFLOW_BLOCK_PLUGINS`` (never import these) take comma-separated distribution names or short
   names; a short name that two distributions claim is refused (a warning that lists them; the list
   acts on neither), as is a name that matches nothing. Two distributions claiming one short name, or
   declaring one component name, are warnings (:func:`warnings`) that name both distributions and
   versions; looking up a component two usable plugins declare is a :class:`PluginClashError`.
3. **Loading** happens the first time one of a plugin's components (or domains) is looked up: its
   requirement on the ``bondflow`` distribution (from its metadata) is checked against the installed
   core, its module is imported, its ``bondflow_register(register)`` hook is called (pluggy), the plugin
   API range it declares there (``register.api``) is checked against :data:`bondflow.API_VERSION`, its
   component entry points are loaded, and then, only if all of that succeeded, what it registered takes
   effect. A plugin that fails any step is recorded with its distribution name, version and error (see
   :func:`list_plugins`); looking up one of its components raises :class:`PluginLoadError` with that
   error, and every other plugin keeps working.

Nothing is written onto the classes a plugin provides: :func:`provider_of` answers which plugin provides
a name or a class. Every discovery, import, registration and failure is appended to :func:`trace` (and
logged on the ``bondflow.plugins`` logger). Tests and notebooks add in-process plugins with
:func:`register_plugin` and remove them with :func:`unregister_plugin`.

This module imports no plugin until one is loaded (and pluggy's manager is made then), so ``bondflow
plugins --names`` costs the metadata scan only. The registrar a hook receives is
:class:`bondflow.hookspecs.Registrar`, documented with the hooks; version ranges are read by
:mod:`bondflow.versions`.
"""

from __future__ import annotations

import difflib
import importlib
import importlib.metadata as metadata
import logging
import os
import re
import threading
import time
import traceback
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from types import ModuleType
from typing import TYPE_CHECKING, Any

from .versions import version_satisfies

if TYPE_CHECKING:  # (the registrar, and pluggy with it, is imported when a plugin loads)
    from .hookspecs import Registrar

__all__ = ["get_component", "registry", "list_plugins", "loaded_plugins", "provider_of", "components_of",
           "resolve", "trace", "reset", "register_plugin", "unregister_plugin", "load_domain", "effects", "warnings",
           "load_target", "version_satisfies", "PluginInfo", "Registrar", "PluginError", "PluginLoadError",
           "PluginClashError", "AmbiguousPluginError", "UnknownComponentError", "GROUP", "COMPONENT_GROUP",
           "DOMAIN_GROUP", "ENV_ALLOW", "ENV_BLOCK"]

log = logging.getLogger("bondflow.plugins")

GROUP = "bondflow"
COMPONENT_GROUP = "bondflow.components"
DOMAIN_GROUP = "bondflow.domains"
ENV_ALLOW = "BONDFLOW_PLUGINS"
ENV_BLOCK = "BONDFLOW_BLOCK_PLUGINS"
CORE_MODULE = "bondflow.builtins"
CORE_DIST = "bondflow"


# ----- errors -------------------------------------------------------------------------------------
class PluginError(LookupError):
    """Base of the plugin manager's errors; ``str()`` is the full message."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class UnknownComponentError(PluginError, KeyError):
    """No installed plugin provides the name (a KeyError, so mapping code works unchanged)."""

    def __init__(self, message: str, name: str):
        super().__init__(message)
        self.name = name


class PluginLoadError(PluginError):
    """The plugin that provides a name failed to load (import, compatibility, registration), or is blocked
    or not allowed."""


class PluginClashError(PluginError):
    """Two plugins claim one component name."""


class AmbiguousPluginError(PluginError):
    """A short plugin name that more than one distribution claims; the message lists them."""


# ----- 1. discovery: metadata only ------------------------------------------------------------------
def _norm(name: str) -> str:
    """A distribution or plugin name as PEP 503 normalises it (case, ``-``, ``_`` and ``.`` alike)."""
    return re.sub(r"[-_.]+", "-", name).lower()


@dataclass
class PluginInfo:
    """What is known about one plugin (one distribution).

    ``name``: its short name (the entry-point name, an alias); ``distribution`` and ``version``: the
    providing distribution, which identifies it; ``module``: the plugin module; ``declared``: component
    names from its ``bondflow.components`` entry points (known without import), with ``targets`` what each
    loads (``module:Class``); ``domains``: declared domain names; ``requires``: its requirement on the
    ``bondflow`` distribution, from its metadata (``">=0.1,<0.2"``; ``""`` if none); ``api``: the plugin API
    range it declared (after loading); ``status``: one of ``"not loaded"``, ``"loaded"``, ``"failed"``,
    ``"blocked"``, ``"not allowed"``; ``error``: the load error (with the last traceback line) when failed;
    ``registered``: component names it provides (after loading); ``problems``: non-fatal inconsistencies
    (e.g. a name registered but not declared); ``load_seconds``: time taken to import and register.
    """

    name: str
    distribution: str
    version: str
    module: str
    declared: tuple[str, ...] = ()
    domains: tuple[str, ...] = ()
    targets: dict[str, str] = field(default_factory=dict)
    requires: str = ""
    api: str = ""
    status: str = "not loaded"
    error: str = ""
    registered: tuple[str, ...] = ()
    registered_domains: tuple[str, ...] = ()
    registered_effects: tuple[str, ...] = ()
    problems: list[str] = field(default_factory=list)
    load_seconds: float = 0.0
    in_process: bool = False
    _object: Any = field(default=None, repr=False)
    #: an in-process plugin's component classes, by name (its "entry points", given as classes)
    _classes: dict[str, type] = field(default_factory=dict, repr=False)

    @property
    def key(self) -> str:
        """The plugin's identity: its normalised distribution name."""
        return _norm(self.distribution)

    @property
    def label(self) -> str:
        """``distribution version`` (what error messages name)."""
        return f"{self.distribution} {self.version}"

    @property
    def components(self) -> tuple[str, ...]:
        """The names this plugin provides: the registered ones once loaded, else the declared ones."""
        return self.registered if self.status == "loaded" else self.declared


def _dist_of(ep: Any) -> tuple[str, str, Any]:
    dist = getattr(ep, "dist", None)
    if dist is None:
        return "?", "?", None
    return dist.metadata["Name"] or "?", dist.version or "?", dist


def _core_requirement(dist: Any) -> str:
    """The version range a distribution's metadata requires of ``bondflow`` (``Requires-Dist``), or ""."""
    for req in (getattr(dist, "requires", None) or []):
        m = re.match(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)\s*(\[[^\]]*\])?\s*\(?([^;()]*)\)?\s*(;.*)?$", req)
        if m and _norm(m.group(1)) == CORE_DIST and not (m.group(4) and "extra" in m.group(4)):
            return m.group(3).strip()
    return ""


def _core_info() -> PluginInfo:
    from . import __version__, builtins

    return PluginInfo("core", CORE_DIST, __version__, CORE_MODULE, declared=tuple(builtins.ENTRY_POINTS),
                      targets=dict(builtins.ENTRY_POINTS))


def discover() -> tuple[list[PluginInfo], list[str]]:
    """Every installed plugin from entry-point metadata (nothing imported), the core first; and the
    problems of metadata that belongs to no plugin (a component entry point of a distribution with no
    plugin entry point)."""
    found = metadata.entry_points()
    infos: dict[str, PluginInfo] = {}
    orphans: list[str] = []
    for ep in found.select(group=GROUP):
        dname, version, dist = _dist_of(ep)
        if _norm(dname) == CORE_DIST:
            continue  # (an older core's metadata: the core's components come from bondflow.builtins)
        module = ep.value.split(":")[0].strip()
        known = infos.get(_norm(dname))
        if known is not None:
            known.problems.append(f"declares a second plugin entry point {ep.name} = {ep.value!r} in {GROUP!r}; "
                                  f"a distribution is one plugin, so it is ignored")
            continue
        infos[_norm(dname)] = PluginInfo(ep.name, dname, version, module, requires=_core_requirement(dist))
    for group in (COMPONENT_GROUP, DOMAIN_GROUP):
        for ep in found.select(group=group):
            dname = _dist_of(ep)[0]
            if _norm(dname) == CORE_DIST:
                continue
            info = infos.get(_norm(dname))
            if info is None:
                orphans.append(f"{dname}: entry point {ep.name!r} in {group!r} belongs to no plugin (the "
                               f"distribution has no entry point in {GROUP!r}); ignored")
                continue
            if group == COMPONENT_GROUP:
                if ep.name in info.targets:
                    info.problems.append(f"declares component {ep.name!r} twice in {COMPONENT_GROUP!r}")
                    continue
                info.declared = (*info.declared, ep.name)
                info.targets[ep.name] = ep.value.strip()
            else:
                info.domains = (*info.domains, ep.name)
    return [_core_info(), *sorted(infos.values(), key=lambda i: (i.key, i.name))], orphans


# ----- 2. policy: identity, allow and block lists, clashes -------------------------------------------
def _matches(name: str, infos: Iterator[PluginInfo] | list[PluginInfo]) -> list[PluginInfo]:
    """The plugins ``name`` identifies: the one whose distribution it names, else those whose short name
    it is (several when distributions share one)."""
    infos = list(infos)
    n = _norm(name)
    by_dist = [i for i in infos if i.key == n]
    return by_dist or [i for i in infos if _norm(i.name) == n]


def _ambiguous(name: str, hits: list[PluginInfo]) -> str:
    return (f"{name!r} is the short name of {len(hits)} plugins: {', '.join(i.label for i in hits)}; "
            f"name one by its distribution ({' or '.join(repr(i.distribution) for i in hits)})")


class Policy:
    """What the environment allows, decided once per manager from the two variables (see the module doc).

    ``allowed`` and ``blocked``: the plugin keys the variables select (None: no allow list); ``warnings``:
    names that match no plugin or more than one (acted on for neither)."""

    def __init__(self, infos: list[PluginInfo], allow: list[str], block: list[str]):
        self.allow_names, self.block_names = allow, block
        self.warnings: list[str] = []
        self.allowed = self._select(ENV_ALLOW, allow, infos) if allow else None
        self.blocked = self._select(ENV_BLOCK, block, infos)

    def _select(self, var: str, names: list[str], infos: list[PluginInfo]) -> set[str]:
        keys: set[str] = set()
        for n in names:
            hits = _matches(n, infos)
            if not hits:
                self.warnings.append(f"{var} names {n!r}, which is no installed plugin; plugins are "
                                     f"{sorted(f'{i.name} ({i.distribution})' for i in infos)}")
            elif len(hits) > 1:
                self.warnings.append(f"{var} names {n!r}, which is ambiguous: {_ambiguous(n, hits)}; "
                                     f"{var} does not act on it")
            else:
                keys.add(hits[0].key)
        return keys

    def status(self, info: PluginInfo) -> str:
        """``"blocked"``, ``"not allowed"`` or ``"not loaded"`` (may be used); the core is always usable."""
        if info.module == CORE_MODULE and not info.in_process:
            if info.key in self.blocked:
                info.problems.append(f"the core's own components cannot be blocked ({ENV_BLOCK} names it); "
                                     f"they stay available")
            return "not loaded"
        if info.key in self.blocked:
            return "blocked"
        if self.allowed is not None and info.key not in self.allowed:
            return "not allowed"
        return "not loaded"

    def why_unusable(self, info: PluginInfo) -> str:
        if info.status == "blocked":
            return f"it is blocked by {ENV_BLOCK}={','.join(self.block_names)!r}"
        if info.status == "not allowed":
            return f"{ENV_ALLOW}={','.join(self.allow_names)!r} does not list it"
        return f"it failed to load: {info.error}"


def _env_list(var: str) -> list[str]:
    raw = os.environ.get(var, "")
    return [x.strip() for x in raw.split(",") if x.strip()]


# ----- 3. loading ----------------------------------------------------------------------------------
def load_target(target: str) -> Any:
    """What an entry-point value ``module:attr.attr`` names (``module`` alone: the module), imported."""
    module, _, attrs = target.partition(":")
    obj: Any = importlib.import_module(module.strip())
    for part in filter(None, attrs.strip().split(".")):
        obj = getattr(obj, part)
    return obj


def _short_error(exc: BaseException) -> str:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {tb[-1].filename}:{tb[-1].lineno})" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


class PluginManager:
    """Discovers plugins, applies the policy, and loads each on first use. One per process (see
    :func:`_manager`); use the module-level functions."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self._pm: Any = None  # the pluggy manager, made when the first plugin loads
        self.plugins: dict[str, PluginInfo] = {}  # key: normalised distribution name
        self.providers: dict[str, list[str]] = {}  # component name -> plugin keys that declare it
        self.domain_providers: dict[str, list[str]] = {}
        self.components: dict[str, type] = {}  # provided, by name
        self.component_plugin: dict[str, str] = {}  # provided name -> plugin key
        self.effect_docs: dict[str, str] = {}
        self.clashes: dict[str, list[str]] = {}  # name -> plugin keys that registered it
        self.events: list[str] = []
        infos, orphans = discover()
        self.policy = Policy(infos, _env_list(ENV_ALLOW), _env_list(ENV_BLOCK))
        #: problems of the environment that belong to no one plugin (a variable naming no plugin, a short
        #: name claimed twice, a component name declared twice)
        self.warnings: list[str] = [*orphans, *self.policy.warnings]
        for info in infos:
            self._add(info)
        self._warn_about_shared_names()

    # -- bookkeeping
    def _trace(self, msg: str) -> None:
        self.events.append(msg)
        log.debug(msg)

    def _add(self, info: PluginInfo) -> PluginInfo:
        key = info.key
        if key in self.plugins:
            raise PluginError(f"a plugin from {info.distribution} is already known: {self.plugins[key].label} "
                              f"(plugin {self.plugins[key].name!r})")
        info.status = self.policy.status(info)
        self.plugins[key] = info
        for n in info.declared:
            self.providers.setdefault(n, []).append(key)
        for d in info.domains:
            self.domain_providers.setdefault(d, []).append(key)
        extra = f" ({info.status})" if info.status != "not loaded" else ""
        self._trace(f"discovered {info.label} plugin {info.name!r} -> {info.module}: "
                    f"{len(info.declared)} components{extra}")
        return info

    def _warn_about_shared_names(self) -> None:
        short: dict[str, list[PluginInfo]] = {}
        for info in self.plugins.values():
            short.setdefault(_norm(info.name), []).append(info)
        for group in short.values():
            if len(group) > 1:
                self.warnings.append(f"plugin name {group[0].name!r} is claimed by {len(group)} distributions: "
                                     f"{' and '.join(i.label for i in group)}; allow and block lists and "
                                     f"check_plugin refuse it: name one by its distribution")
        for name, keys in self.providers.items():
            usable = self._usable(keys)
            if len(usable) > 1:
                self.warnings.append(self._clash_message(name, usable, declared=True))

    def _key(self, info: PluginInfo) -> str:
        return info.key

    def _usable(self, keys: list[str]) -> list[str]:
        return [k for k in keys if self.plugins[k].status in ("not loaded", "loaded")]

    def _clash_message(self, name: str, keys: list[str], declared: bool = False) -> str:
        labels = [self.plugins[k].label for k in dict.fromkeys(keys)]
        verb = "declared" if declared else "claimed"
        return (f"component name {name!r} is {verb} by more than one plugin: {' and '.join(labels)}; "
                f"uninstall one, or block it with {ENV_BLOCK}=<distribution>")

    def resolve(self, name: str) -> PluginInfo:
        """The plugin ``name`` (distribution or short name) identifies. Raises :class:`AmbiguousPluginError`
        for a short name several distributions claim, :class:`PluginError` for none."""
        hits = _matches(name, self.plugins.values())
        if len(hits) > 1:
            raise AmbiguousPluginError(f"plugin {_ambiguous(name, hits)}")
        if not hits:
            known = sorted(f"{i.name} ({i.distribution})" for i in self.plugins.values())
            raise PluginError(f"no plugin named {name!r}; plugins are {known}")
        return hits[0]

    # -- loading
    @property
    def pm(self) -> Any:
        if self._pm is None:
            import pluggy  # (not at import: listing plugins needs no hook machinery)

            from . import hookspecs

            self._pm = pluggy.PluginManager(hookspecs.PROJECT)
            self._pm.add_hookspecs(hookspecs)
        return self._pm

    def _load(self, key: str) -> PluginInfo:
        with self._lock:
            info = self.plugins[key]
            if info.status != "not loaded":
                return info
            t0 = time.perf_counter()
            self._trace(f"importing {info.label} ({info.module})")
            if info.requires and not info.in_process:
                from . import __version__

                if version_satisfies(__version__, info.requires) is False:
                    return self._fail(info, f"it requires bondflow {info.requires} (its metadata), but bondflow "
                                            f"{__version__} is installed: install a bondflow in that range, or a "
                                            f"version of {info.distribution} made for bondflow {__version__}")
            try:
                obj = info._object if info._object is not None else importlib.import_module(info.module)
            except BaseException as exc:  # noqa: BLE001 - isolate any failure of a third-party import
                if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                    raise
                return self._fail(info, f"import of {info.module} failed: {_short_error(exc)}")
            try:
                self._register(info, obj)
            except BaseException as exc:  # noqa: BLE001
                if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                    raise
                if isinstance(exc, PluginError):
                    return self._fail(info, str(exc))
                return self._fail(info, f"registration failed: {_short_error(exc)}")
            info.load_seconds = time.perf_counter() - t0
            info.status = "loaded"
            self._trace(f"loaded {info.label} ({info.module}) in {info.load_seconds * 1e3:.1f} ms: "
                        f"{', '.join(info.registered) or 'no components'}")
            return info

    def _fail(self, info: PluginInfo, msg: str) -> PluginInfo:
        info.status = "failed"
        info.error = msg
        self._trace(f"FAILED {info.label}: {msg}")
        log.warning("bondflow plugin %s failed to load: %s", info.label, msg)
        return info

    def _call_hooks(self, info: PluginInfo, obj: Any) -> tuple[Registrar, list[Any]]:
        """Register ``obj`` with pluggy (which validates its hooks against the specifications) and call its
        ``bondflow_register``; returns the registrar and what ``bondflow_component_names`` listed."""
        pm_name = info.distribution
        if self.pm.get_plugin(pm_name) is None:
            self.pm.register(obj, name=pm_name)
        impls = [i for i in self.pm.hook.bondflow_register.get_hookimpls() if i.plugin_name == pm_name]
        if not impls:
            self.pm.unregister(name=pm_name)
            raise PluginError(f"{info.module} implements no bondflow_register(register) hook "
                              f"(mark it with bondflow.hookspecs.hookimpl)")
        from .hookspecs import Registrar

        others = [p for p in self.pm.get_plugins() if p is not obj]
        reg = Registrar(info)
        try:
            self.pm.subset_hook_caller("bondflow_register", remove_plugins=others)(register=reg)
            listed = self.pm.subset_hook_caller("bondflow_component_names", remove_plugins=others)()
        except BaseException:
            self.pm.unregister(name=pm_name)
            raise
        return reg, listed

    def _check_api(self, info: PluginInfo, reg: Registrar) -> None:
        from . import API_VERSION, __version__

        if reg.api_range is None:
            if info.in_process:
                return  # (a plugin of a test or a notebook: it is written for the core it runs in)
            info.problems.append(f"declares no plugin API range: call register.api(\">=1.0,<2\") (the range of "
                                 f"bondflow.API_VERSION it is written for; this core provides {API_VERSION}) in "
                                 f"its bondflow_register hook")
            return
        info.api = reg.api_range
        if version_satisfies(API_VERSION, reg.api_range) is False:
            raise PluginError(f"it is written for the bondflow plugin API {reg.api_range} (its register.api), but "
                              f"bondflow {__version__} provides plugin API {API_VERSION}: install a bondflow "
                              f"whose API is in that range, or a version of {info.distribution} made for API "
                              f"{API_VERSION}")

    def _entry_point_classes(self, info: PluginInfo, reg: Registrar) -> dict[str, type]:
        """The classes the plugin's component entry points name, with those it registered; a legacy entry
        point whose value is a module (not ``module:Class``) must be registered by the hook."""
        from .components import Component
        from .models import Model

        out = dict(reg.components)
        for name, target in info.targets.items():
            if ":" not in target:
                if name not in reg.components:
                    # (the older form: one entry point per name, all naming the plugin module)
                    cls = getattr(importlib.import_module(info.module.split(".")[0]), name, None)
                    if not (isinstance(cls, type) and issubclass(cls, (Component, Model))):
                        continue  # reported below as declared but not provided
                    out[name] = cls
                if not info.in_process:
                    info.problems.append(f"entry point {name} = {target!r} names a module; point it at what it "
                                         f"loads: {name} = \"{out[name].__module__}:{out[name].__qualname__}\"")
                continue
            try:
                cls = info._classes[name] if name in info._classes else load_target(target)
            except Exception as exc:  # noqa: BLE001
                raise PluginError(f"its entry point {name} = {target!r} in {COMPONENT_GROUP!r} cannot be loaded: "
                                  f"{_short_error(exc)}") from exc
            if not (isinstance(cls, type) and issubclass(cls, (Component, Model))):
                raise PluginError(f"its entry point {name} = {target!r} names {cls!r}, which is not a "
                                  f"bondflow.Component or bondflow.Model subclass")
            if name in reg.components and reg.components[name] is not cls:
                raise PluginError(f"registers {name!r} as {reg.components[name].__module__}."
                                  f"{reg.components[name].__qualname__}, but its entry point names {target!r}")
            out[name] = cls
        return out

    def _register(self, info: PluginInfo, obj: Any) -> None:
        reg, listed = self._call_hooks(info, obj)
        try:
            self._check_api(info, reg)
            provided = self._entry_point_classes(info, reg)
            from .ports import register_domain

            for d in reg.domains:
                register_domain(d)
        except BaseException:
            self.pm.unregister(name=info.distribution)
            raise
        from . import effects as port_effects

        for pe in reg.port_effects:
            port_effects.register(pe, info.label)
        key = info.key
        known_classes = {cls: k for n, k in self.component_plugin.items() for cls in [self.components[n]]}
        for name, cls in provided.items():
            # the same plugin module seen twice (installed, and registered in process by its own tests)
            # is not a clash, nor is one class registered again under its name
            owner = self.component_plugin.get(name)
            if owner is not None and owner != key and self.components[name] is cls:
                continue
            rivals = [k for k in self._usable(self.providers.get(name, []))
                      if k != key and self.plugins[k].module != info.module and k != owner]
            if owner is not None and owner != key:
                rivals.append(owner)
            if rivals:
                # a clash disables the name only; the plugin's other components stay usable
                self.clashes[name] = list(dict.fromkeys([*rivals, key]))
                info.problems.append(self._clash_message(name, self.clashes[name]))
                self._trace(f"CLASH {self._clash_message(name, self.clashes[name])}")
                continue
            self.components[name] = cls
            self.component_plugin[name] = key
            known_classes.setdefault(cls, key)
            self._trace(f"{info.label} provides {name} = {cls.__module__}.{cls.__qualname__}")
            if name not in info.declared and not info.in_process:
                info.problems.append(f"registers {name!r}, which is not declared as an entry point in "
                                     f"{COMPONENT_GROUP!r}: it cannot be found before the plugin is loaded")
        for name in info.declared:
            if name not in provided:
                info.problems.append(f"declares {name!r} in {COMPONENT_GROUP!r} but does not provide it: its entry "
                                     f"point {info.targets.get(name, '')!r} names no class and the hook did not "
                                     f"register it")
        if listed:
            names = {n for part in listed for n in (part or [])}
            if names != set(provided):
                info.problems.append(f"bondflow_component_names() lists {sorted(names)} but the plugin provides "
                                     f"{sorted(provided)}")
        self.effect_docs.update(reg.effects)
        info.registered = tuple(n for n in provided if self.component_plugin.get(n) == key)
        info.registered_domains = tuple(d.name for d in reg.domains)
        info.registered_effects = tuple(reg.effects)
        if info.in_process:
            for n in info.registered:
                if key not in self.providers.setdefault(n, []):
                    self.providers[n].append(key)

    # -- lookup
    def names(self) -> list[str]:
        """Every component name known, declared or registered, in a stable order."""
        seen = dict.fromkeys(self.providers)
        seen.update(dict.fromkeys(self.components))
        return list(seen)

    def get(self, name: str) -> type:
        if name in self.clashes:
            raise PluginClashError(self._clash_message(name, self.clashes[name]))
        if name in self.components:
            return self.components[name]
        keys = self.providers.get(name, [])
        if not keys:
            raise UnknownComponentError(self._unknown_message(name), name)
        usable = self._usable(keys)
        if len(usable) > 1:
            raise PluginClashError(self._clash_message(name, usable))
        if not usable:
            info = self.plugins[keys[0]]
            raise PluginLoadError(f"component {name!r} is provided by {info.label} (plugin {info.name!r}), "
                                  f"but {self.policy.why_unusable(info)}")
        info = self._load(usable[0])
        if info.status == "failed":
            raise PluginLoadError(f"component {name!r} is provided by {info.label} (plugin {info.name!r}), "
                                  f"which failed to load: {info.error}")
        if name in self.clashes:
            raise PluginClashError(self._clash_message(name, self.clashes[name]))
        if name not in self.components:
            raise PluginLoadError(f"{info.label} declares component {name!r} in its {COMPONENT_GROUP!r} entry "
                                  f"points but does not provide it; it provides "
                                  f"{list(info.registered) or 'nothing'}")
        return self.components[name]

    def _unknown_message(self, name: str) -> str:
        names = self.names()
        close = difflib.get_close_matches(name, names, n=3, cutoff=0.6)
        close += [n for n in names if n.lower() == name.lower() and n not in close]
        hint = f" Did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
        groups = []
        for info in self.plugins.values():
            comps = info.components
            if comps:
                shown = ", ".join(comps[:25]) + (", ..." if len(comps) > 25 else "")
                groups.append(f"{info.label}: {shown}")
        listing = "; ".join(groups) or "none"
        return f"no component named {name!r} in any installed bondflow plugin.{hint} Available: {listing}"

    def provider(self, what: str | type) -> PluginInfo:
        if isinstance(what, type):
            return self._provider_of_class(what)
        key = self.component_plugin.get(what)
        if key is None:
            keys = self.providers.get(what, [])
            if not keys:
                raise UnknownComponentError(self._unknown_message(what), what)
            usable = self._usable(keys) or keys
            if len(usable) > 1:
                raise PluginClashError(self._clash_message(what, usable))
            key = usable[0]
        return self.plugins[key]

    def _provider_of_class(self, cls: type) -> PluginInfo:
        for name, c in self.components.items():
            if c is cls:
                return self.plugins[self.component_plugin[name]]
        target = f"{cls.__module__}:{cls.__qualname__}"
        hits = [i for i in self.plugins.values() if target in i.targets.values()]
        if len(hits) == 1:
            return hits[0]
        if len(hits) > 1:
            raise PluginClashError(f"class {target} is named by more than one plugin: "
                                   f"{' and '.join(i.label for i in hits)}")
        raise UnknownComponentError(f"class {cls.__module__}.{cls.__qualname__} is provided by no plugin: no "
                                    f"entry point names it and no loaded plugin registered it", cls.__name__)

    def load_domain(self, name: str) -> bool:
        keys = self._usable(self.domain_providers.get(name, []))
        for k in keys:
            self._load(k)
        return any(self.plugins[k].status == "loaded" for k in keys)

    # -- in-process plugins
    def add_in_process(self, obj: Any, name: str, version: str, distribution: str | None,
                       components: Mapping[str, Any] | None = None) -> PluginInfo:
        mod = obj.__name__ if isinstance(obj, ModuleType) else f"<in-process {name}>"
        targets = {n: (c if isinstance(c, str) else f"{c.__module__}:{c.__qualname__}")
                   for n, c in (components or {}).items()}
        info = PluginInfo(name, distribution or name, version, mod, declared=tuple(targets), targets=targets,
                          in_process=True, _object=obj)
        info._classes = {n: c for n, c in (components or {}).items() if not isinstance(c, str)}
        info = self._add(info)
        if info.status == "not loaded":
            self._load(info.key)
        if info.status == "failed":
            err = info.error
            self._remove(info.key)
            raise PluginLoadError(f"in-process plugin {info.label}: {err}")
        return info

    def _remove(self, key: str) -> None:
        info = self.plugins.pop(key)
        for n, keys in list(self.providers.items()):
            if key in keys:
                keys.remove(key)
                if not keys:
                    del self.providers[n]
        for n in [n for n, k in self.component_plugin.items() if k == key]:
            del self.component_plugin[n]
            del self.components[n]
        for e in info.registered_effects:
            self.effect_docs.pop(e, None)
        from . import effects as port_effects

        port_effects.unregister_from(info.label)
        for n, keys in list(self.clashes.items()):
            if key in keys:
                del self.clashes[n]
        if self._pm is not None and self._pm.get_plugin(info.distribution) is not None:
            self._pm.unregister(name=info.distribution)
        self._trace(f"removed {info.label}")


def __getattr__(name: str) -> Any:
    # PEP 562: the registrar lives with the hooks (bondflow.hookspecs, which imports pluggy)
    if name == "Registrar":
        from .hookspecs import Registrar

        return Registrar
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


_MANAGER: PluginManager | None = None
_MANAGER_LOCK = threading.Lock()


def _manager() -> PluginManager:
    global _MANAGER
    if _MANAGER is None:
        with _MANAGER_LOCK:
            if _MANAGER is None:
                _MANAGER = PluginManager()
    return _MANAGER


# ----- the read-only mapping ----------------------------------------------------------------------
class ComponentRegistry(Mapping):
    """Every component name of every usable plugin -> its class, importing a plugin on first lookup.

    ``name in registry()``, ``len()``, iteration and ``provider(name)`` read metadata only;
    ``registry()[name]`` imports the providing plugin. A missing name raises
    :class:`UnknownComponentError` (a KeyError) naming it, with close matches and what exists.
    """

    def __init__(self, manager: PluginManager):
        self._m = manager

    def __getitem__(self, name: str) -> type:
        return self._m.get(name)

    def __iter__(self) -> Iterator[str]:
        return iter(self._m.names())

    def __len__(self) -> int:
        return len(self._m.names())

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and (name in self._m.components or name in self._m.providers)

    def provider(self, name: str) -> PluginInfo:
        """The plugin that provides (or declares) ``name``, without importing it."""
        return provider_of(name)

    def __repr__(self) -> str:
        return f"<bondflow component registry: {len(self)} names>"


# ----- public API ---------------------------------------------------------------------------------
def get_component(name: str) -> type:
    """The component class registered as ``name``, importing its plugin on first use.

    Raises :class:`UnknownComponentError` (a KeyError) for a name no plugin provides,
    :class:`PluginLoadError` if its plugin failed to load or is blocked, and
    :class:`PluginClashError` if two plugins claim it.
    """
    if not isinstance(name, str):
        raise TypeError(f"get_component expects a component name (str), got {name!r}")
    return _manager().get(name)


def registry() -> ComponentRegistry:
    """The read-only mapping of component names to classes (lazy; see :class:`ComponentRegistry`)."""
    return ComponentRegistry(_manager())


def resolve(name: str) -> PluginInfo:
    """The plugin that ``name`` identifies: a distribution name (``"bondflow-electrical"``), or a short
    name (``"electrical"``) that one distribution claims. Raises :class:`AmbiguousPluginError`, listing the
    distributions, for a short name several claim, and :class:`PluginError` for a name that matches none.
    Imports nothing."""
    return _manager().resolve(name)


def load(name: str) -> PluginInfo:
    """Load the plugin ``name`` identifies (:func:`resolve`) unless it is loaded, blocked or not allowed;
    returns its record, whose ``status`` and ``error`` say how it went (a failure does not raise)."""
    m = _manager()
    info = m.resolve(name)
    return m._load(info.key) if info.status == "not loaded" else info


def components_of(name: str) -> dict[str, type]:
    """The components of the plugin ``name`` identifies (:func:`resolve`), by registered name, loading it.
    Raises :class:`PluginLoadError` if it cannot be loaded."""
    info = load(name)
    if info.status != "loaded":
        raise PluginLoadError(f"plugin {info.label} is {info.status}: "
                              f"{info.error or _manager().policy.why_unusable(info)}")
    return {n: get_component(n) for n in info.registered}


def list_plugins(load: bool = False) -> list[PluginInfo]:
    """Every plugin found (installed and in-process), with versions, status and load errors.

    ``load=True`` first imports every usable plugin (so ``registered`` and load errors are filled in).
    """
    m = _manager()
    if load:
        for key, info in list(m.plugins.items()):
            if info.status == "not loaded":
                m._load(key)
    return list(m.plugins.values())


def loaded_plugins() -> list[PluginInfo]:
    """The plugins imported and registered so far in this process."""
    return [i for i in _manager().plugins.values() if i.status == "loaded"]


def provider_of(what: str | type) -> PluginInfo:
    """The plugin that provides a component: by registered name (from metadata; no import), or by class
    (a loaded plugin that provides it, else the plugin whose entry point names it). Raises
    :class:`UnknownComponentError` when none does, :class:`PluginClashError` when two do."""
    return _manager().provider(what)


def load_domain(name: str) -> bool:
    """Import the plugins that declare domain ``name`` (group ``bondflow.domains``); True if one loaded."""
    return _manager().load_domain(name)


def effects() -> dict[str, str]:
    """Effect names declared by the loaded plugins (``register.effect``, ``register.port_effect``) ->
    description."""
    return dict(_manager().effect_docs)


def warnings() -> list[str]:
    """Problems that belong to no one plugin: a variable naming no plugin or an ambiguous one, a short
    name two distributions claim, a component name two usable plugins declare."""
    return list(_manager().warnings)


def trace() -> list[str]:
    """What the manager did, in order: discoveries, imports, which plugin provided which name, failures."""
    return list(_manager().events)


def reset() -> None:
    """Forget everything and rediscover (re-reads the environment variables). Components already
    imported stay imported; in-process plugins are dropped."""
    global _MANAGER
    with _MANAGER_LOCK:
        if _MANAGER is not None:
            from . import effects as port_effects

            for info in _MANAGER.plugins.values():
                port_effects.unregister_from(info.label)
        _MANAGER = None


def register_plugin(plugin: Any, name: str, version: str = "0", distribution: str | None = None,
                    components: Mapping[str, Any] | None = None) -> PluginInfo:
    """Register an in-process plugin (a module or any object with a ``bondflow_register`` hookimpl)
    now, under plugin name ``name`` (and distribution ``distribution``, default ``name``). ``components``:
    what an installed plugin's component entry points would say, name -> class (or ``"module:Class"``).
    Same checks as an installed plugin (clashes, hook validity, the API range); raises
    :class:`PluginLoadError` if it fails. Undo with :func:`unregister_plugin`."""
    return _manager().add_in_process(plugin, name, version, distribution, components)


def unregister_plugin(name: str) -> None:
    """Remove an in-process plugin added by :func:`register_plugin` and the components it registered."""
    m = _manager()
    for key, info in list(m.plugins.items()):
        if info.name == name and info.in_process:
            m._remove(key)
            return
    raise PluginError(f"no in-process plugin named {name!r}; in-process plugins: "
                      f"{[i.name for i in m.plugins.values() if i.in_process]}")
