"""The plugin manager: entry-point discovery, lazy loading, isolation, clash detection.

A plugin is a distribution with

* one entry point in the group ``bondflow`` whose value is its plugin module (the module that
  implements the hooks of :mod:`bondflow.hookspecs`), and
* one entry point per component in the group ``bondflow.components``: the entry point's *name* is the
  component's registered name and its *value* is the same plugin module (optionally one per domain in
  ``bondflow.domains``).

Discovery reads these entry points from the installed distributions' metadata
(:func:`importlib.metadata.entry_points`) and imports nothing, so listing every installed component is
cheap. A plugin module is imported, and its ``bondflow_register(register)`` hook called, the first time
one of its components is looked up (:func:`get_component`, ``registry()[name]``).

Isolation: a plugin that fails to import or to register is recorded with its distribution name,
version and error (see :func:`list_plugins`); looking up one of its components raises
:class:`PluginLoadError` with that error, and every other plugin keeps working. Two distributions that
claim one component name make that name an error (:class:`PluginClashError`) naming both
distributions and their versions; other names are unaffected.

Environment variables, read when the manager is first used (or at :func:`reset`):

``BONDFLOW_PLUGINS``
    comma-separated plugin names (entry-point name or distribution name, e.g. ``electrical`` or
    ``bondflow-electrical``): only these plugins are used. The core's own components are always used.
``BONDFLOW_BLOCK_PLUGINS``
    comma-separated plugin names that are never imported.

Every discovery, import, registration and failure is appended to :func:`trace` (and logged on the
``bondflow.plugins`` logger), so "which plugin provided what" has an answer.

Tests and notebooks can add in-process plugins with :func:`register_plugin` and remove them with
:func:`unregister_plugin`.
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
from typing import Any

import pluggy

from . import hookspecs

__all__ = ["get_component", "registry", "list_plugins", "loaded_plugins", "provider_of", "trace", "reset",
           "register_plugin", "unregister_plugin", "load_domain", "effects", "warnings", "PluginInfo", "PluginError",
           "PluginLoadError", "PluginClashError", "UnknownComponentError", "GROUP", "COMPONENT_GROUP",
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
    """The plugin that provides a name failed to import or register, or is blocked / not allowed."""


class PluginClashError(PluginError):
    """Two plugins claim one component name."""


# ----- records ------------------------------------------------------------------------------------
def _norm(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


@dataclass
class PluginInfo:
    """What is known about one plugin.

    ``name``: its entry-point name; ``distribution`` and ``version``: the providing distribution;
    ``module``: the plugin module; ``declared``: component names from its ``bondflow.components``
    entry points (known without import); ``domains``: declared domain names; ``status``: one of
    ``"not loaded"``, ``"loaded"``, ``"failed"``, ``"blocked"``, ``"not allowed"``; ``error``: the
    load error (with the last traceback lines) when failed; ``registered``: component names it
    registered (after loading); ``problems``: non-fatal inconsistencies (e.g. a name registered but
    not declared); ``load_seconds``: time taken to import and register.
    """

    name: str
    distribution: str
    version: str
    module: str
    declared: tuple[str, ...] = ()
    domains: tuple[str, ...] = ()
    status: str = "not loaded"
    error: str = ""
    registered: tuple[str, ...] = ()
    registered_domains: tuple[str, ...] = ()
    registered_effects: tuple[str, ...] = ()
    problems: list[str] = field(default_factory=list)
    load_seconds: float = 0.0
    in_process: bool = False
    _object: Any = field(default=None, repr=False)

    @property
    def label(self) -> str:
        """``distribution version`` (what error messages name)."""
        return f"{self.distribution} {self.version}"

    @property
    def components(self) -> tuple[str, ...]:
        """The names this plugin provides: the registered ones once loaded, else the declared ones."""
        return self.registered if self.status == "loaded" else self.declared


# ----- the registrar handed to bondflow_register ---------------------------------------------------
class Registrar:
    """The ``register`` object a plugin's ``bondflow_register(register)`` hook receives.

    ``register.component(cls, name=None)``, ``register.domain(domain)``,
    ``register.effect(name, description)``. Nothing takes effect until the hook returns without error.
    """

    def __init__(self, plugin: PluginInfo):
        self._plugin = plugin
        self.components: dict[str, type] = {}
        self.domains: list[Any] = []
        self.effects: dict[str, str] = {}

    def component(self, cls: type, name: str | None = None) -> type:
        """Make component type ``cls`` (a :class:`bondflow.Component` subclass, or a reusable word model: a
        :class:`bondflow.Model` subclass) available as ``name`` (default: ``cls.__name__``); returns ``cls``."""
        from .components import Component
        from .models import Model

        who = self._plugin.label
        if not (isinstance(cls, type) and issubclass(cls, (Component, Model))):
            raise TypeError(f"{who}: register.component expects a bondflow.Component or bondflow.Model "
                            f"subclass, got {cls!r}")
        name = cls.__name__ if name is None else name
        if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_.]*", name):
            raise ValueError(f"{who}: component name {name!r} for {cls.__name__} must be an identifier "
                             f"(letters, digits, '_' and '.')")
        if name in self.components and self.components[name] is not cls:
            raise ValueError(f"{who}: registers two different classes as {name!r}: "
                             f"{self.components[name].__qualname__} and {cls.__qualname__}")
        self.components[name] = cls
        return cls

    def domain(self, domain: Any) -> Any:
        """Add a physical domain (a :class:`bondflow.Domain`); returns it."""
        from .ports import Domain

        if not isinstance(domain, Domain):
            raise TypeError(f"{self._plugin.label}: register.domain expects a bondflow.Domain, got {domain!r}")
        self.domains.append(domain)
        return domain

    def effect(self, name: str, description: str) -> None:
        """Declare an effect name this plugin's components understand (e.g. ``"gravity"``), so a scene
        that selects it globally can be checked; the components still list it in ``effects``."""
        if not isinstance(name, str) or not name:
            raise ValueError(f"{self._plugin.label}: effect name must be a non-empty string, got {name!r}")
        self.effects[name] = str(description)


# ----- the manager --------------------------------------------------------------------------------
def _env_list(var: str) -> list[str]:
    raw = os.environ.get(var, "")
    return [x.strip() for x in raw.split(",") if x.strip()]


def _short_error(exc: BaseException) -> str:
    tb = traceback.extract_tb(exc.__traceback__)
    where = f" (at {tb[-1].filename}:{tb[-1].lineno})" if tb else ""
    return f"{type(exc).__name__}: {exc}{where}"


class PluginManager:
    """Discovers plugins from entry points and loads each on first use. One per process (see
    :func:`_manager`); use the module-level functions."""

    def __init__(self) -> None:
        self._lock = threading.RLock()
        self.pm = pluggy.PluginManager(hookspecs.PROJECT)
        self.pm.add_hookspecs(hookspecs)
        self.plugins: dict[str, PluginInfo] = {}  # key: normalised distribution name + ":" + ep name
        self.providers: dict[str, list[str]] = {}  # component name -> plugin keys that claim it
        self.domain_providers: dict[str, list[str]] = {}
        self.components: dict[str, type] = {}  # registered, by name
        self.component_plugin: dict[str, str] = {}  # registered name -> plugin key
        self.effect_docs: dict[str, str] = {}
        self.clashes: dict[str, list[str]] = {}  # name -> plugin keys that registered it
        self.events: list[str] = []
        self.warnings: list[str] = []  # problems of the environment (e.g. a variable naming no plugin)
        self.allow = _env_list(ENV_ALLOW)
        self.block = _env_list(ENV_BLOCK)
        self._discover()

    # -- bookkeeping
    def _trace(self, msg: str) -> None:
        self.events.append(msg)
        log.debug(msg)

    def _select(self, info: PluginInfo) -> str:
        ids = {_norm(info.name), _norm(info.distribution)}
        if info.module == CORE_MODULE:
            blocked = ids & {_norm(b) for b in self.block}
            if blocked:
                info.problems.append(f"the core's own components cannot be blocked ({ENV_BLOCK} names "
                                     f"{sorted(blocked)}); they stay available")
            return "not loaded"
        if ids & {_norm(b) for b in self.block}:
            return "blocked"
        if self.allow and not ids & {_norm(a) for a in self.allow}:
            return "not allowed"
        return "not loaded"

    def _add(self, info: PluginInfo) -> PluginInfo:
        key = f"{_norm(info.distribution)}:{info.name}"
        if key in self.plugins:
            raise PluginError(f"a plugin {info.name!r} from {info.distribution} is already known")
        info.status = self._select(info)
        self.plugins[key] = info
        for n in info.declared:
            self.providers.setdefault(n, []).append(key)
        for d in info.domains:
            self.domain_providers.setdefault(d, []).append(key)
        extra = f" ({info.status})" if info.status != "not loaded" else ""
        self._trace(f"discovered {info.label} plugin {info.name!r} -> {info.module}: "
                    f"{len(info.declared)} components{extra}")
        return info

    # -- discovery: metadata only
    def _discover(self) -> None:
        plugin_eps = metadata.entry_points(group=GROUP)
        by_dist_module: dict[tuple[str, str], PluginInfo] = {}
        infos: list[PluginInfo] = []
        for ep in plugin_eps:
            dist = ep.dist
            dname = dist.metadata["Name"] if dist is not None else "?"
            version = dist.version if dist is not None else "?"
            info = PluginInfo(ep.name, dname, version, ep.value.split(":")[0].strip())
            by_dist_module[(_norm(dname), info.module)] = info
            infos.append(info)
        for group, attr in ((COMPONENT_GROUP, "declared"), (DOMAIN_GROUP, "domains")):
            for ep in metadata.entry_points(group=group):
                dname = ep.dist.metadata["Name"] if ep.dist is not None else "?"
                module = ep.value.split(":")[0].strip()
                info = by_dist_module.get((_norm(dname), module))
                if info is None:
                    msg = (f"{dname}: entry point {ep.name!r} in {group!r} names module {module!r}, but the "
                           f"distribution has no entry point in {GROUP!r} with that module; ignored")
                    self._trace(msg)
                    owners = [i for i in infos if _norm(i.distribution) == _norm(dname)]
                    for o in owners:
                        o.problems.append(msg)
                    continue
                setattr(info, attr, (*getattr(info, attr), ep.name))
        if not any(i.module == CORE_MODULE for i in infos):
            # the core is not installed with its metadata (e.g. used from a source tree on PYTHONPATH):
            # its built-ins are still a plugin, known by the list the module keeps
            from . import __version__, builtins

            infos.insert(0, PluginInfo("core", CORE_DIST, __version__, CORE_MODULE,
                                       declared=tuple(builtins.NAMES)))
        infos.sort(key=lambda i: (i.module != CORE_MODULE, _norm(i.distribution), i.name))
        for info in infos:
            self._add(info)
        known = {_norm(x) for i in infos for x in (i.name, i.distribution)}
        for var, names in ((ENV_ALLOW, self.allow), (ENV_BLOCK, self.block)):
            for n in names:
                if _norm(n) not in known:
                    msg = (f"{var} names {n!r}, which is no installed plugin; plugins are "
                           f"{sorted(i.name for i in infos)}")
                    self.warnings.append(msg)
                    self._trace(msg)
                    log.warning(msg)

    # -- loading
    def _load(self, key: str) -> PluginInfo:
        info = self.plugins[key]
        if info.status != "not loaded":
            return info
        with self._lock:
            if info.status != "not loaded":
                return info
            t0 = time.perf_counter()
            try:
                obj = info._object if info._object is not None else importlib.import_module(info.module)
            except BaseException as exc:  # noqa: BLE001 - isolation: any failure of a plugin is reported
                if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                    raise
                return self._fail(info, f"import of {info.module} failed: {_short_error(exc)}")
            try:
                self._register(info, obj)
            except BaseException as exc:  # noqa: BLE001
                if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                    raise
                if isinstance(exc, PluginClashError):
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

    def _register(self, info: PluginInfo, obj: Any) -> None:
        pm_name = f"{info.distribution}:{info.name}"
        if self.pm.get_plugin(pm_name) is None:
            self.pm.register(obj, name=pm_name)  # validates the hook signatures against the specs
        impls = [i for i in self.pm.hook.bondflow_register.get_hookimpls() if i.plugin_name == pm_name]
        if not impls:
            self.pm.unregister(name=pm_name)
            raise PluginError(f"{info.module} implements no bondflow_register(register) hook "
                              f"(mark it with bondflow.hookspecs.hookimpl)")
        others = [p for p in self.pm.get_plugins() if p is not obj]
        reg = Registrar(info)
        try:
            self.pm.subset_hook_caller("bondflow_register", remove_plugins=others)(register=reg)
            from .ports import register_domain

            for d in reg.domains:
                register_domain(d)
        except BaseException:
            self.pm.unregister(name=pm_name)
            raise
        key = self._key(info)
        known_classes = set(self.components.values())
        for name, cls in reg.components.items():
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
            if cls not in known_classes:
                cls.provider = info.distribution
            self._trace(f"{info.label} provides {name} = {cls.__module__}.{cls.__qualname__}")
            if name not in info.declared and not info.in_process:
                info.problems.append(f"registers {name!r}, which is not declared as an entry point in "
                                     f"{COMPONENT_GROUP!r}: it cannot be found before the plugin is loaded")
        for name in info.declared:
            if name not in reg.components:
                info.problems.append(f"declares {name!r} in {COMPONENT_GROUP!r} but does not register it")
        listed = self.pm.subset_hook_caller("bondflow_component_names", remove_plugins=others)()
        if listed:
            names = {n for part in listed for n in (part or [])}
            if names != set(reg.components):
                info.problems.append(
                    f"bondflow_component_names() lists {sorted(names)} but the plugin registered "
                    f"{sorted(reg.components)}")
            if not info.in_process and names != set(info.declared):
                info.problems.append(
                    f"bondflow_component_names() lists {sorted(names)} but the {COMPONENT_GROUP!r} entry "
                    f"points declare {sorted(info.declared)}")
        self.effect_docs.update(reg.effects)
        info.registered = tuple(n for n in reg.components if self.component_plugin.get(n) == key)
        info.registered_domains = tuple(d.name for d in reg.domains)
        info.registered_effects = tuple(reg.effects)
        if info.in_process:
            for n in info.registered:
                if key not in self.providers.setdefault(n, []):
                    self.providers[n].append(key)

    def _key(self, info: PluginInfo) -> str:
        return f"{_norm(info.distribution)}:{info.name}"

    def _clash_message(self, name: str, keys: list[str]) -> str:
        labels = [self.plugins[k].label for k in dict.fromkeys(keys)]
        return (f"component name {name!r} is claimed by more than one plugin: {' and '.join(labels)}; "
                f"uninstall one, or block it with {ENV_BLOCK}=<plugin name>")

    # -- lookup
    def names(self) -> list[str]:
        """Every component name known, declared or registered, in a stable order."""
        seen = dict.fromkeys(self.providers)
        seen.update(dict.fromkeys(self.components))
        return list(seen)

    def _usable(self, keys: list[str]) -> list[str]:
        return [k for k in keys if self.plugins[k].status in ("not loaded", "loaded")]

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
            if info.status == "blocked":
                why = f"it is blocked by {ENV_BLOCK}={os.environ.get(ENV_BLOCK, '')!r}"
            elif info.status == "not allowed":
                why = f"{ENV_ALLOW}={os.environ.get(ENV_ALLOW, '')!r} does not list it"
            else:
                why = f"it failed to load: {info.error}"
            raise PluginLoadError(f"component {name!r} is provided by {info.label} (plugin {info.name!r}), "
                                  f"but {why}")
        info = self._load(usable[0])
        if info.status == "failed":
            raise PluginLoadError(f"component {name!r} is provided by {info.label} (plugin {info.name!r}), "
                                  f"which failed to load: {info.error}")
        if name not in self.components:
            raise PluginLoadError(f"{info.label} declares component {name!r} in its {COMPONENT_GROUP!r} entry "
                                  f"points but did not register it; it registered "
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

    def load_domain(self, name: str) -> bool:
        keys = self._usable(self.domain_providers.get(name, []))
        for k in keys:
            self._load(k)
        return any(self.plugins[k].status == "loaded" for k in keys)

    # -- in-process plugins
    def add_in_process(self, obj: Any, name: str, version: str, distribution: str | None) -> PluginInfo:
        mod = obj.__name__ if isinstance(obj, ModuleType) else f"<in-process {name}>"
        info = PluginInfo(name, distribution or name, version, mod, in_process=True, _object=obj)
        info = self._add(info)
        key = self._key(info)
        if info.status == "not loaded":
            self._load(key)
        if info.status == "failed":
            err = info.error
            self._remove(key)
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
        for n, keys in list(self.clashes.items()):
            if key in keys:
                del self.clashes[n]
        pm_name = f"{info.distribution}:{info.name}"
        if self.pm.get_plugin(pm_name) is not None:
            self.pm.unregister(name=pm_name)
        self._trace(f"removed {info.label}")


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


def provider_of(name: str) -> PluginInfo:
    """The plugin that provides component ``name`` (from metadata; no import)."""
    m = _manager()
    key = m.component_plugin.get(name)
    if key is None:
        keys = m.providers.get(name, [])
        if not keys:
            raise UnknownComponentError(m._unknown_message(name), name)
        usable = m._usable(keys) or keys
        if len(usable) > 1:
            raise PluginClashError(m._clash_message(name, usable))
        key = usable[0]
    return m.plugins[key]


def load_domain(name: str) -> bool:
    """Import the plugins that declare domain ``name`` (group ``bondflow.domains``); True if one loaded."""
    return _manager().load_domain(name)


def effects() -> dict[str, str]:
    """Effect names declared by the loaded plugins (``register.effect``) -> description."""
    return dict(_manager().effect_docs)


def warnings() -> list[str]:
    """Problems that belong to no one plugin, e.g. ``BONDFLOW_PLUGINS`` naming a plugin that is not installed."""
    return list(_manager().warnings)


def trace() -> list[str]:
    """What the manager did, in order: discoveries, imports, which plugin provided which name, failures."""
    return list(_manager().events)


def reset() -> None:
    """Forget everything and rediscover (re-reads the environment variables). Components already
    imported stay imported; in-process plugins are dropped."""
    global _MANAGER
    with _MANAGER_LOCK:
        _MANAGER = None


def register_plugin(plugin: Any, name: str, version: str = "0", distribution: str | None = None) -> PluginInfo:
    """Register an in-process plugin (a module or any object with a ``bondflow_register`` hookimpl)
    now, under plugin name ``name``. Same checks as an installed plugin (clashes, hook validity);
    raises :class:`PluginLoadError` if it fails. Undo with :func:`unregister_plugin`."""
    return _manager().add_in_process(plugin, name, version, distribution)


def unregister_plugin(name: str) -> None:
    """Remove an in-process plugin added by :func:`register_plugin` and the components it registered."""
    m = _manager()
    for key, info in list(m.plugins.items()):
        if info.name == name and info.in_process:
            m._remove(key)
            return
    raise PluginError(f"no in-process plugin named {name!r}; in-process plugins: "
                      f"{[i.name for i in m.plugins.values() if i.in_process]}")
