"""The kernels' disk cache: kept between processes, found again, and derived anew when the source changes."""

from __future__ import annotations

import importlib
import sys
import textwrap

import pytest

from bondflow.cache import cache_folder
from bondflow.compile import kernels

COMPONENT = '''
from bondflow import Component, Param, Power, State


class Spring(Component):
    """A test component: a linear spring on a generic port."""

    ports = (Power("port"),)
    parameters = (Param("k", "{port.e}/({port.f}*s)", 1.0),)
    states = (State("x", "{port.f}*s", 0.0),)

    def equations(self, s):
        return [s.der(s.x) - s.port.f, s.port.e - COEFF * s.k * s.x]


COEFF = {coeff}
'''


@pytest.fixture
def package(tmp_path, monkeypatch):
    """A package ``springpkg`` on sys.path whose module ``springs`` defines ``Spring``; returns a writer."""
    root = tmp_path / "src"
    (root / "springpkg").mkdir(parents=True)
    (root / "springpkg" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(root))
    monkeypatch.setenv("BONDFLOW_CACHE_DIR", str(tmp_path / "cache"))

    def write(coeff: int):
        (root / "springpkg" / "springs.py").write_text(textwrap.dedent(COMPONENT.replace("{coeff}", str(coeff))))
        for name in ("springpkg.springs", "springpkg"):
            sys.modules.pop(name, None)
        kernels._FINGERPRINTS.pop("springpkg", None)
        kernels._CACHE.clear()
        return importlib.import_module("springpkg.springs").Spring

    yield write, tmp_path / "cache" / "kernels"
    for name in ("springpkg.springs", "springpkg"):
        sys.modules.pop(name, None)
    kernels._FINGERPRINTS.pop("springpkg", None)
    kernels._CACHE.clear()


def test_a_kernel_is_written_and_read_back_without_deriving_it(package, monkeypatch):
    write, cache = package
    spring = write(2)
    derived = kernels.kernel_for(spring(k=3.0), (1,))
    assert len(list(cache.glob("*.json"))) == 1
    kernels._CACHE.clear()

    def no_derivation(*args, **kwargs):
        raise AssertionError("derived again")

    monkeypatch.setattr(kernels.Kernel, "__init__", no_derivation)
    read = kernels.kernel_for(spring(k=3.0), (1,))
    assert read is not derived
    assert read.source == derived.source and read.equations == derived.equations
    assert (read.jac_y, read.jac_yp, read.linear, read.local) == (derived.jac_y, derived.jac_yp, derived.linear,
                                                                   derived.local)
    assert [str(e) for e in read.symbolic] == [str(e) for e in derived.symbolic]


def test_editing_the_components_package_derives_its_kernel_again(package):
    write, cache = package
    first = kernels.kernel_for(write(2)(), (1,))
    second = kernels.kernel_for(write(5)(), (1,))
    assert "2*" in first.equations[1] and "5*" in second.equations[1]
    assert len(list(cache.glob("*.json"))) == 2


def test_a_module_edited_and_reloaded_in_a_running_session_is_derived_again(package):
    write, cache = package
    first = kernels.kernel_for(write(2)(), (1,))
    remembered = dict(kernels._FINGERPRINTS)  # the running session's hash of the files as they were
    spring = write(17)  # another size, so that a coarse file clock cannot hide the edit
    kernels._FINGERPRINTS.update(remembered)
    second = kernels.kernel_for(spring(), (1,))
    assert "2*" in first.equations[1] and "17*" in second.equations[1]


def test_a_corrupt_entry_is_derived_again_and_replaced(package):
    write, cache = package
    spring = write(2)
    kernels.kernel_for(spring(), (1,))
    (entry,) = cache.glob("*.json")
    entry.write_text("{not json")
    kernels._CACHE.clear()
    again = kernels.kernel_for(spring(), (1,))
    assert again.n_eq == 2
    assert kernels.Kernel.from_json(entry.read_text()).source == again.source


def test_the_cache_can_be_turned_off(package, monkeypatch):
    write, cache = package
    monkeypatch.setenv("BONDFLOW_CACHE_DIR", "off")
    assert cache_folder("kernels") is None
    kernels.kernel_for(write(2)(), (1,))
    assert not cache.exists()


def test_a_class_made_in_a_function_is_not_kept(package):
    from bondflow import Component, Param, Power

    _, cache = package

    def make(gain: float):
        class Gain(Component):
            ports = (Power("port", "electrical"),)
            parameters = (Param("R", "ohm", 1.0),)

            def equations(self, s):
                return [s.port.e - gain * s.R * s.port.f]

        return Gain

    a, b = kernels.kernel_for(make(2.0)(), (1,)), kernels.kernel_for(make(3.0)(), (1,))
    assert a.equations != b.equations  # each closure its own kernel
    assert not cache.exists() or not list(cache.glob("*.json"))
