"""symgait: evolve readable CPG walking controllers for the DARwIn-OP by genetic programming.

Subpackages: ``symgait.walking`` (what a gait is, walking tasks and their scores, the hand-tuned CPGs,
rates), ``symgait.sim`` (the DART simulation and its observation layout), ``symgait.gp`` (the GP
engine, no physics), ``symgait.evaluation`` (evaluators), ``symgait.evolution`` (runs end to end),
``symgait.export`` (Python and C code generation), ``symgait.study`` (the study's experiments).
"""

__version__ = "0.1.0"

from symgait.blas import pin_blas as _pin_blas

_pin_blas()  # before anything loads numpy: see symgait.blas
