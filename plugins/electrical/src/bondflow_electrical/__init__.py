"""bondflow-electrical: the electrical library of bondflow.

Pins carry (potential [V], current into the component [A]). Modules by role:
:mod:`.interfaces` (pins, the two-pin base), :mod:`.passive` (R, C, L, ground,
ideal transformer), :mod:`.sources` (DC, step, sine, pulse, PWL and
signal-driven voltage and current sources), :mod:`.switches` (ideal switches,
events), :mod:`.semiconductors` (ideal and Shockley diodes, Ebers-Moll NPN,
ideal op-amp), :mod:`.mosfets` (level-1 NMOS, PMOS with charges), :mod:`.machines`
(EMF, rotor, DC motor), :mod:`.sensors`, :mod:`.checks` (:func:`check_grounded`: a
circuit part without ground), :mod:`.examples`.
"""

from .checks import check_grounded
from .interfaces import OnePin, TwoPin
from .machines import DCMotor, DCMotorModel, EMF, Rotor
from .mosfets import NMOS, PMOS
from .passive import Capacitor, Conductor, Ground, IdealTransformer, Inductor, Resistor
from .semiconductors import NPN, PNP, IdealDiode, IdealOpAmp, ShockleyDiode
from .sensors import CurrentSensor, PotentialSensor, VoltageSensor
from .sources import (ConstantCurrent, ConstantVoltage, PulseCurrent, PulseVoltage, PWLCurrent, PWLVoltage,
                      SignalCurrent, SignalVoltage, SineCurrent, SineVoltage, StepCurrent, StepVoltage)
from .switches import IdealSwitch, TimedSwitch

__version__ = "0.1.0"

__all__ = ["check_grounded", "OnePin", "TwoPin", "DCMotor", "DCMotorModel", "EMF", "Rotor", "Capacitor", "Conductor",
           "Ground", "IdealTransformer", "Inductor", "Resistor", "NMOS", "PMOS", "NPN", "PNP", "IdealDiode",
           "IdealOpAmp", "ShockleyDiode", "CurrentSensor", "PotentialSensor", "VoltageSensor", "ConstantCurrent",
           "ConstantVoltage", "PulseCurrent", "PulseVoltage", "PWLCurrent", "PWLVoltage", "SignalCurrent",
           "SignalVoltage", "SineCurrent", "SineVoltage", "StepCurrent", "StepVoltage", "IdealSwitch", "TimedSwitch"]
