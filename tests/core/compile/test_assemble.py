"""Pass 4, assembly (bondflow.compile.assemble.assemble): one CompiledDAE with its junction rows and names."""

from __future__ import annotations

import numpy as np
import pytest

from bondflow.compile.aliases import join_aliases
from bondflow.compile.assemble import assemble
from bondflow.compile.flatten import flatten
from bondflow.compile.groups import group_kernels

from ..helpers import dc_motor, series_rlc


def assembled(model):
    flat = flatten(model)
    ports = join_aliases(flat)
    groups = group_kernels(flat, ports)
    return flat, ports, groups, assemble(flat, ports, groups)


def test_equations_are_the_groups_rows_then_the_junction_rows():
    _, ports, groups, dae = assembled(series_rlc())
    assert dae.n == dae.n_eq == dae.n_var == 7
    assert dae.jrow0 == groups.n_rows == 6
    assert dae.A.shape == (1, 7) and dae.A.nnz == 4  # e_src - e_r - e_l - e_c
    assert dae.equation_owner(6) == "j (One-junction balance)"
    assert dae.equation_owner(0).startswith("src (SE: ")
    # not yet classified: that is the structure pass's
    assert (dae.kinds == 0).all() and dae.index == 0


def test_names_units_and_every_alias_read_the_same_unknown():
    flat, _, _, dae = assembled(dc_motor())
    names, units = dae.names_of(np.arange(dae.n))
    assert names == dae.names and units == dae.units
    assert "La.p" in names and dict(zip(names, units))["La.p"] == "Wb"
    aliases = dae.alias
    # each port's effort and flow by its dotted path, the junctions' ones included
    assert {"el.b1.e", "el.b1.f", "gy.p2.f", "J.port.f"} <= set(aliases)
    for name, found in aliases.items():
        assert dae._resolver(name) == found, name  # one name at a time, without the map
    assert aliases["J.port.f"] == (dae.names.index("J.port.f"), 1)
    # names of some unknowns are those of the list of all
    some = np.array([5, 1, 3])
    assert dae.names_of(some)[0] == [dae.names[i] for i in some]


def test_the_residual_of_the_assembled_model_is_zero_at_a_consistent_point():
    from bondflow.solver.initial import consistent_init

    _, _, _, dae = assembled(series_rlc())
    from bondflow.compile.structure import classify

    classify(dae)
    y, yp, _ = consistent_init(dae, 0.0, dae.y0, dae.yp0, rtol=1e-10, atol=1e-12)
    assert np.max(np.abs(dae.residual(0.0, y, yp))) == pytest.approx(0.0, abs=1e-10)
