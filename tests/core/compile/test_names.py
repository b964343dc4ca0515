"""Names made when asked for: looking one name up (``CompiledDAE.lookup``) agrees with the map of
every alias without making that map, and the names of some unknowns (``names_of``, what a reduced
model asks for) agree with the list of all (a large model's map and list take a while)."""

import numpy as np
import pytest

from bondflow.elements import C, MSE, R
from bondflow.junctions import One, Zero
from bondflow.models import Model
from bondflow.signals import Sine
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model

from ..helpers import planar_push


class Stage(Model):
    def __init__(self, name=None, /):
        super().__init__(name)
        node, series = self.add("node", Zero()), self.add("series", One())
        self.add("r", R(R=2.0))
        self.add("c", C(C=0.5))
        self.expose("inlet", series)
        self.connect(series, self.r.port)
        self.connect(series, node)
        self.connect(node, self.c.port)
        self.expose("outlet", node)


def _word_models() -> Model:
    m = Model("chain")
    src = m.add("src", MSE(domain="electrical"))
    m.connect(m.add("sine", Sine(amplitude=2.0)).y, src.u)
    a, b = m.add("a", Stage()), m.add("b", Stage())
    m.connect(src.port, a.inlet)
    m.connect(a.outlet, b.inlet)
    m.connect(b.outlet, m.add("load", R(R=3.0)).port)
    return m


@pytest.mark.parametrize("make", [lambda: rc_ladder_model(4), _word_models, planar_push])
@pytest.mark.parametrize("eliminate", [False, True])
def test_each_name_looked_up_alone_reads_what_the_alias_map_reads(make, eliminate):
    full = make().compile(eliminate=eliminate)
    dae = getattr(full, "full", full)
    alone = {name: dae.lookup(name) for name in make().compile().alias}  # names of a fresh compile
    assert dae._alias is None  # nothing above made the whole map
    assert alone == dae.alias  # made now: the same (index, sign) for every name


def test_unknown_names_still_fail_with_a_suggestion():
    dae = rc_ladder_model(3).compile()
    with pytest.raises(KeyError, match="did you mean"):
        dae.lookup("c3.port.g")
    with pytest.raises(KeyError):
        dae.lookup("nowhere.q")


@pytest.mark.parametrize("make", [lambda: rc_ladder_model(4), _word_models, planar_push])
def test_names_of_some_unknowns_are_those_of_the_list_of_all(make):
    dae = make().compile()
    some = np.random.default_rng(3).choice(dae.n, size=dae.n // 2, replace=False)
    names, units = dae.names_of(some)
    assert dae._names is None  # made for those only
    assert names == [dae.names[i] for i in some] and units == [dae.units[i] for i in some]
    reduced = make().compile(eliminate=True)
    assert reduced.names == [reduced.full.names[i] for i in reduced.plan.kept]
    assert reduced.units == [reduced.full.units[i] for i in reduced.plan.kept]
