"""symgait: evolve readable CPG walking controllers for the DARwIn-OP by genetic programming.

Subpackages: ``symgait.sim`` (the DART simulation), ``symgait.gp`` (the GP engine, no physics),
``symgait.export`` (Python and C code generation), ``symgait.evolution`` (runs end to end).
"""

__version__ = "0.1.0"
