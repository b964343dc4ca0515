"""``constant_jacobian``: a kernel's partial derivatives that depend on parameters only, and a model
whose kernels all have them (affine in y and y', with a Jacobian that a run never changes)."""

from bondflow import Model, One, Zero
from bondflow.compile.kernels import kernel_for
from bondflow.elements import C, MR, MSE, R, NonlinearR
from bondflow.signals import Constant, Sine
from bondflow_testset.rc_ladder_bond_graph import rc_ladder_model


def _kernel(comp, sizes=(1,)):
    return kernel_for(comp, sizes)


def test_linear_laws_and_sources_have_a_constant_jacobian():
    assert _kernel(R(R=2.0)).constant_jacobian  # e - R f: derivatives 1 and -R
    assert _kernel(C(C=0.5)).constant_jacobian  # e - q / C, q' - f
    assert _kernel(Sine(amplitude=1.0), (1,)).constant_jacobian  # y - A sin(2 pi f t): d/dy = 1, t in F only


def test_laws_of_the_unknowns_do_not():
    assert not _kernel(NonlinearR(law="a*f*Abs(f)", a=1.0)).constant_jacobian  # d/df depends on f
    assert not _kernel(MR(), (1, 1)).constant_jacobian  # e - u f: d/df = u, an unknown (a signal)


def test_a_model_is_constant_when_every_kernel_is_and_a_reduced_model_follows():
    ladder = rc_ladder_model(5)
    assert ladder.compile().constant_jacobian
    assert ladder.compile(eliminate=True).constant_jacobian
    m = Model("valve")
    src, node, s = m.add("src", MSE(domain="electrical")), m.add("n", Zero()), m.add("s", One())
    m.connect(m.add("u", Constant(k=2.0)).y, src.u)
    m.connect(src.port, node)
    m.connect(node, m.add("c", C(C=1.0)).port)
    m.connect(node, s)
    m.connect(s, m.add("orifice", NonlinearR(law="a*f*Abs(f)", a=1.0)).port)
    assert not m.compile().constant_jacobian


def test_the_flag_survives_the_disk_cache_form():
    from bondflow.compile.kernels import Kernel

    for comp in (R(R=2.0), NonlinearR(law="a*f*Abs(f)", a=1.0)):
        k = _kernel(comp)
        assert Kernel.from_json(k.to_json()).constant_jacobian is k.constant_jacobian
