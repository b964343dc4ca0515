"""bondflow: acausal bond-graph modelling and simulation of mechatronic systems."""

__version__ = "0.1.0"
