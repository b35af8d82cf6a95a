"""Shared by the export tests: hypothesis strategies for random gaits and observations, fixed specs."""

from __future__ import annotations

import math

import numpy as np
import sympy
from hypothesis import strategies as st

from symgait.export import ExportError
from symgait.export._table import check_formula
from symgait.operators import GP_FUNCTIONS, bell, pdiv
from symgait.robot import JOINT_NAMES, LEG_DOFS, LOWER, UPPER
from symgait.sim.observation import N_SENSORS
from symgait.walking import INPUT_SYMBOLS, GaitSpec

PHI = INPUT_SYMBOLS[0]
ROLL, PITCH, DROLL, DPITCH, LOAD, LOAD_OTHER, COP_X, COP_Y = INPUT_SYMBOLS[1:]
TOLERANCE = 1e-9
EXTREMES = (0.0, -0.0, math.nan, math.inf, -math.inf, 1e300, -1e300, 1e-300, -5e-324, 1e-7, 1e154)


def cpg_spec(name: str = "cpg") -> GaitSpec:
    """The baseline-like hand-written CPG of the export proof."""
    return GaitSpec(
        formulas={
            "hip_roll": 0.16 * sympy.sin(PHI),
            "knee": 0.12 * bell(PHI - 1.75),
            "hip_pitch": -0.06 * bell(PHI - 1.75) + 0.11 * sympy.sin(PHI + 1.34),
            "ankle_pitch": -0.06 * bell(PHI - 1.75) - 0.11 * sympy.sin(PHI + 1.34),
            "ankle_roll": -0.16 * sympy.sin(PHI),
        },
        posture={"hip_pitch": -0.43, "knee": 0.78, "ankle_pitch": -0.39},
        stride_duration=1.54,
        name=name,
    )


def feedback_spec(name: str = "golden_gait") -> GaitSpec:
    """A fixed gait using every primitive, feedback inputs, powers and a quotient (golden files)."""
    return GaitSpec(
        formulas={
            "hip_yaw": 0.02 * sympy.cos(2 * PHI),
            "hip_roll": 0.16 * sympy.sin(PHI) - 0.05 * sympy.tanh(3.0 * ROLL),
            "hip_pitch": -0.06 * bell(PHI - 1.75) + 0.11 * sympy.sin(PHI + 1.34) + 0.1 * PITCH,
            "knee": 0.12 * bell(PHI - 1.75) ** 2 + pdiv(0.01 * DPITCH, LOAD + 0.1),
            "ankle_pitch": -0.06 * bell(PHI - 1.75) - 0.11 * sympy.sin(PHI + 1.34) + 0.02 * COP_X / (1 + LOAD_OTHER ** 2),
            "ankle_roll": -0.16 * sympy.sin(PHI) + 0.3 * COP_Y - 0.01 * DROLL ** 3,
        },
        posture={"hip_pitch": -0.43, "knee": 0.78, "ankle_pitch": -0.39, "hip_roll": 0.01},
        stride_duration=1.54,
        fixed={"j_shoulder_r": 0.3, "j_shoulder_l": -0.3, "j_tilt": 0.2},
        name=name,
    )


_constants = st.one_of(
    st.floats(min_value=-3.0, max_value=3.0, allow_nan=False, allow_infinity=False).map(sympy.Float),
    st.sampled_from([0.5, -1.0, 1.75, 1e-7, 1e300, -1e300, 1e-300]).map(sympy.Float),
    st.integers(min_value=-3, max_value=3).map(sympy.Integer),
)
_symbols = st.one_of(st.just(PHI), st.sampled_from(INPUT_SYMBOLS))
_leaves = st.one_of(_symbols, _symbols, _constants)


def _node(children):
    options = []
    for op in GP_FUNCTIONS:
        arity = 2 if op.arity is None else op.arity
        options.append(st.tuples(*([children] * arity)).map(lambda args, op=op: op.build(*args)))
    # integer powers, as canonicalisation (x*x) or a genome file (pow within +/-16) makes them
    options.append(st.tuples(children, st.sampled_from([-3, -2, -1, 2, 3, 5]))
                   .map(lambda a: sympy.Pow(a[0], sympy.Integer(a[1]))))
    return st.one_of(options)


def _printable(expr) -> bool:
    try:
        check_formula(expr)
    except ExportError:
        return False  # e.g. 1/0 folded to zoo by SymPy: not a formula of the language
    return True


formulas = st.recursive(_leaves, _node, max_leaves=14).filter(_printable)


@st.composite
def gait_specs(draw) -> GaitSpec:
    dofs = draw(st.lists(st.sampled_from(LEG_DOFS), min_size=1, max_size=6, unique=True))
    angle = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
    posture = draw(st.dictionaries(st.sampled_from(LEG_DOFS), angle, max_size=6))
    others = [j for j in JOINT_NAMES if not j.startswith(("j_pelvis", "j_thigh", "j_tibia", "j_ankle"))]
    fixed = draw(st.dictionaries(st.sampled_from(others), st.floats(min_value=-4.0, max_value=4.0), max_size=4))
    return GaitSpec(
        formulas={dof: draw(formulas) for dof in dofs},
        stride_duration=draw(st.floats(min_value=0.3, max_value=3.0)),
        posture=posture,
        stand_time=draw(st.floats(min_value=0.0, max_value=1.0)),
        ramp_strides=draw(st.floats(min_value=0.25, max_value=3.0)),
        fixed=fixed,
        name="random",
    )


_values = st.one_of(st.sampled_from(EXTREMES), st.floats(min_value=-5.0, max_value=5.0), st.floats())
observations = st.lists(_values, min_size=N_SENSORS, max_size=N_SENSORS).map(np.array)
times = st.one_of(st.floats(min_value=0.0, max_value=30.0), st.sampled_from([0.0, 0.5, 0.5000001, 1e6]))


def extreme_observations() -> list[np.ndarray]:
    """All-equal observations at each extreme value, and alternating mixes of them."""
    rows = [np.full(N_SENSORS, v) for v in EXTREMES]
    rng = np.random.default_rng(7)
    for _ in range(6):
        rows.append(rng.choice(np.array(EXTREMES), size=N_SENSORS))
    return rows


def within_limits(q) -> bool:
    q = np.asarray(q, dtype=float)
    return q.shape == (len(JOINT_NAMES),) and bool(np.isfinite(q).all() and (q >= LOWER).all() and (q <= UPPER).all())
