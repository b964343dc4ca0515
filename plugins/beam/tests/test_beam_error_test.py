"""The beam element's chord quantities are derived, out of the local error test; its states and port
variables are in it."""

import numpy as np

from bondflow_beam.element import CHORD
from bondflow_beam.examples.rotating_beam import rotating_beam


def test_the_chord_quantities_of_every_element_are_left_out_of_the_error_test():
    dae = rotating_beam(T0=7.0).compile()
    out = {dae.names[i] for i in np.flatnonzero(~dae.error_test)}
    assert out == {f"beam.e{k}.{v}" for k in range(1, 11) for v in CHORD}
