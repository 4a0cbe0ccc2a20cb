"""Each FMU's variables, declared once: name, causality, variability, type, unit, start, description.

Everything else reads these tuples: the pythonfmu slave registers them (in this order, so a
variable's value reference is its index), the build completes the model description from them
(units, starts, InitialUnknowns), the native FMU's C header is generated from them,
``aarwake info`` prints them and the tests hold the docs' variable tables against them.
Adding an output is one line here. Plain data, no imports beyond the standard library: the
FMU embeds this module.

A start that depends on the table in use is named by ``start_from`` (a key of
:data:`TABLE_STARTS`), not typed as a number. A parameter whose value the FMU derives from the
table in use (V_tanker, rho) starts at :data:`FROM_TABLE` (0: "take it from the table"), and the
value in use is a calculated parameter beside it (V_tanker_used, rho_used), so that a host that
writes every start value back changes nothing. An output's size for the parity rule between two
implementations (the C FMU and the Python one) is named by ``parity_scale`` (a key of
:data:`PARITY_SCALES`), and :func:`parity_report` applies the rule.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = [
    "Variable",
    "UNITS",
    "TABLE_STARTS",
    "FROM_TABLE",
    "CAUSALITIES",
    "SINGLE_POINT_MODEL",
    "SINGLE_POINT_VARIABLES",
    "LANDMARK_OUTPUTS",
    "LOADS_MODEL",
    "LOADS_VARIABLES",
    "variables_of",
    "names",
    "value_references",
    "start_values",
    "value_in_use",
    "PARITY_RELATIVE",
    "PARITY_SCALES",
    "RECEIVER_PARITY_SCALES",
    "parity_scale",
    "parity_report",
]

#: every unit an FMU uses: name -> SI base-unit exponents (the model description's UnitDefinitions)
UNITS = {
    "m": {"m": "1"},
    "rad": {"rad": "1"},
    "m/s": {"m": "1", "s": "-1"},
    "rad/s": {"rad": "1", "s": "-1"},
    "N": {"kg": "1", "m": "1", "s": "-2"},
    "N.m": {"kg": "1", "m": "2", "s": "-2"},
    "kg/m3": {"kg": "1", "m": "-3"},
    "1": {},
}

#: starts taken from the table in use: name -> (meta key, factor); start = factor * meta[key]
TABLE_STARTS = {
    "one_span_behind": ("span_m", -1.0),  # the note's contact position, one tanker span behind the apex
}
#: the start of a parameter that the FMU takes from the table in use unless the host sets another value
FROM_TABLE = 0.0
#: the FMI 2.0 causalities the FMUs use (a calculated parameter: a value the FMU derives at initialization)
CAUSALITIES = ("input", "output", "parameter", "calculatedParameter")


#: the parity rule: two implementations of an output agree within max(4 ulp, PARITY_RELATIVE x its
#: scale) (:func:`parity_report`); each output's scale is one of these, as a multiple of the flight's
#: airspeed V (m/s) and the tanker's span b (m): name -> (V exponent, b exponent, factor, why)
PARITY_RELATIVE = 1e-12
PARITY_SCALES = {
    "speed": (1, 0, 1.0, "V: the wake's velocities are a fraction of the airspeed"),
    "rate": (
        1,
        -1,
        100.0,
        "V / delta, delta = b / 100 (the Krasny core): the steepest gradient of the smoothed kernel",
    ),
    "length": (0, 1, 1.0, "b: the wake's landmarks lie within a few spans of the tanker"),
}
#: the loads FMU's scales, on the receiver: name -> (exponent of q S_ref (N), exponent of its b_ref (m), why);
#: :func:`parity_scale` needs the receiver's q S_ref and b_ref for them
RECEIVER_PARITY_SCALES = {
    "force": (1, 0, "q S_ref: the dynamic pressure on the receiver's reference area"),
    "moment": (1, 1, "q S_ref b_ref: the receiver's moments are a force times a fraction of its span"),
    "coefficient": (0, 0, "1: the coefficients are of order one"),
}


@dataclass(frozen=True)
class Variable:
    """One FMI 2.0 scalar variable.

    causality: one of :data:`CAUSALITIES`; variability: "continuous", "discrete" or
    "fixed"; type: "Real", "Boolean" or "String"; unit: a key of :data:`UNITS` for a Real, else
    None; start: the start value (inputs and parameters), or ``start_from``, a key of
    :data:`TABLE_STARTS`; description: the model description's text, which for a Real ends in
    its unit.
    """

    name: str
    causality: str
    variability: str
    type: str
    unit: str | None
    description: str
    start: float | bool | str | None = None
    start_from: str | None = None
    #: an output's size for the parity rule (a key of :data:`PARITY_SCALES`), None if not stated
    parity_scale: str | None = None

    def __post_init__(self):
        if self.causality not in CAUSALITIES:
            raise ValueError(f"{self.name}: causality {self.causality!r}")
        if self.variability not in ("continuous", "discrete", "fixed"):
            raise ValueError(f"{self.name}: variability {self.variability!r}")
        if self.type not in ("Real", "Boolean", "String"):
            raise ValueError(f"{self.name}: type {self.type!r}")
        if (self.type == "Real") != (self.unit in UNITS):
            raise ValueError(f"{self.name}: a Real needs a unit of UNITS, other types none (got {self.unit!r})")
        if self.start_from is not None and self.start_from not in TABLE_STARTS:
            raise ValueError(f"{self.name}: start_from {self.start_from!r} is not among {sorted(TABLE_STARTS)}")
        known = {**PARITY_SCALES, **RECEIVER_PARITY_SCALES}
        if self.parity_scale is not None and self.parity_scale not in known:
            raise ValueError(f"{self.name}: parity_scale {self.parity_scale!r} is not among {sorted(known)}")


def _real(name, causality, unit, text, start=None, start_from=None, variability="continuous", parity_scale=None):
    # a Real's description carries its unit at the end, as the FMU has always shown it
    return Variable(name, causality, variability, "Real", unit, f"{text}, {unit}", start, start_from, parity_scale)


#: the single-point FMU's model name and model identifier (its binary is named after it)
SINGLE_POINT_MODEL = "AARWake"

#: the single-point FMU (docs/conventions.md's contract), in value-reference order
SINGLE_POINT_VARIABLES = (
    _real(
        "x",
        "input",
        "m",
        "receiver CG position along the tanker's x axis (forward), tanker axes",
        start_from="one_span_behind",
    ),
    _real("y", "input", "m", "receiver CG position along the tanker's y axis (starboard), tanker axes", 0.0),
    _real("z", "input", "m", "receiver CG position along the tanker's z axis (down), tanker axes", 0.0),
    _real("phi", "input", "rad", "receiver bank angle relative to tanker axes (Euler roll, applied last)", 0.0),
    _real("theta", "input", "rad", "receiver pitch angle relative to tanker axes (Euler pitch)", 0.0),
    _real("psi", "input", "rad", "receiver yaw angle relative to tanker axes (Euler yaw, applied first)", 0.0),
    _real(
        "u_w", "output", "m/s", "wake velocity U_w along the receiver's x axis (receiver axes)", parity_scale="speed"
    ),
    _real(
        "v_w", "output", "m/s", "wake velocity V_w along the receiver's y axis (receiver axes)", parity_scale="speed"
    ),
    _real(
        "w_w",
        "output",
        "m/s",
        "wake velocity W_w along the receiver's z axis, positive = downwash (receiver axes)",
        parity_scale="speed",
    ),
    _real(
        "p_w",
        "output",
        "rad/s",
        "P1w = dW_w/dy, equivalent roll rate for wing and tailplane (receiver axes)",
        parity_scale="rate",
    ),
    _real(
        "p2_w",
        "output",
        "rad/s",
        "P2w = -dV_w/dz, equivalent roll rate for the fin (receiver axes)",
        parity_scale="rate",
    ),
    _real(
        "q_w",
        "output",
        "rad/s",
        "Q_w = -dW_w/dx, equivalent pitch rate for all surfaces (receiver axes)",
        parity_scale="rate",
    ),
    _real(
        "r_w",
        "output",
        "rad/s",
        "R1w = -dU_w/dy, equivalent yaw rate for wing and tailplane (receiver axes)",
        parity_scale="rate",
    ),
    _real(
        "r2_w", "output", "rad/s", "R2w = dV_w/dx, equivalent yaw rate for the fin (receiver axes)", parity_scale="rate"
    ),
    _real("u_wT", "output", "m/s", "wake velocity along the tanker's x axis (tanker axes)", parity_scale="speed"),
    _real("v_wT", "output", "m/s", "wake velocity along the tanker's y axis (tanker axes)", parity_scale="speed"),
    _real(
        "w_wT",
        "output",
        "m/s",
        "wake velocity along the tanker's z axis, positive = downwash (tanker axes)",
        parity_scale="speed",
    ),
    Variable(
        "in_table",
        "output",
        "discrete",
        "Boolean",
        None,
        "true when the receiver CG lies inside the table's grid box; outside, the position is clamped to the box",
    ),
    Variable(
        "V_tanker",
        "parameter",
        "fixed",
        "Real",
        "m/s",
        "tanker true airspeed, m/s; velocities and rates scale with V_tanker / V_ref; 0 (the start) = the "
        "V_ref of the table in use; V_tanker_used is the value in use",
        FROM_TABLE,
    ),
    Variable(
        "table",
        "parameter",
        "fixed",
        "String",
        None,
        "path of a wake-table .npz file to use instead of the embedded one; empty = embedded",
        "",
    ),
    # where the CG is in the wake (aarwake/runtime/landmarks.py), after the contract's variables so
    # that their value references stay those of docs/conventions.md
    _real(
        "distance_tip_m",
        "output",
        "m",
        "distance of the receiver CG to the nearer tip-vortex centre, in the plane x = const (tanker axes)",
        parity_scale="length",
    ),
    _real(
        "distance_kink_m",
        "output",
        "m",
        "distance of the receiver CG to the nearer line vortex shed at the "
        "trailing-edge kink, in the plane x = const (1e9 for a tanker without a kink)",
        parity_scale="length",
    ),
    _real(
        "distance_sheet_m",
        "output",
        "m",
        "distance of the receiver CG to the vortex sheet (the line vortices' "
        "crossings, centreline to tip), in the plane x = const",
        parity_scale="length",
    ),
    _real(
        "height_above_sheet_m",
        "output",
        "m",
        "height of the receiver CG above the vortex sheet at its y (z_sheet - z; negative below)",
        parity_scale="length",
    ),
    Variable(
        "b_receiver",
        "parameter",
        "fixed",
        "Real",
        "m",
        "receiver wing span, m, for single_point_trusted; default the Tornado's 13.91 m "
        "(aarwake/aircraft/tornado.toml)",
        13.91,
    ),
    Variable(
        "single_point_trusted",
        "output",
        "discrete",
        "Boolean",
        None,
        "false where the accuracy study's region rule (docs/accuracy.md) says the single-point model "
        "misses the 0.001 rolling-moment criterion: near a tip vortex, the kink's vortex or the sheet, "
        "outside the measured x range or the table, or for a span ratio above the measured limit",
    ),
    # the values in use of the parameters taken from the table, after the variables above so that
    # their value references stay
    Variable(
        "V_tanker_used",
        "calculatedParameter",
        "fixed",
        "Real",
        "m/s",
        "tanker true airspeed in use, m/s: V_tanker, or the V_ref of the table in use where V_tanker is 0",
    ),
)

#: the single-point FMU's Real outputs that :func:`aarwake.runtime.landmarks.distances_point` gives, in its order
LANDMARK_OUTPUTS = ("distance_tip_m", "distance_kink_m", "distance_sheet_m", "height_above_sheet_m")

#: the receiver-loads FMU's model name and model identifier
LOADS_MODEL = "AARWakeLoads"

_ADD_NOT_ALSO = (
    "; the wake's increment (with wake minus without, same attitude and rates): add it to your own "
    "aerodynamics and do not also apply the single-point wake velocity or rates"
)


def _increment(name, unit, text):
    scale = {"N": "force", "N.m": "moment", "1": "coefficient"}[unit]
    return _real(name, "output", unit, text + _ADD_NOT_ALSO, parity_scale=scale)


#: the receiver-loads FMU (docs/conventions.md's contract), in value-reference order: inputs, Real
#: outputs, the rest, then the landmark distances (the slave's step reads and writes them as slices)
_SINGLE_POINT_BY_NAME = {v.name: v for v in SINGLE_POINT_VARIABLES}
LOADS_VARIABLES = (
    SINGLE_POINT_VARIABLES[:6]
    + (
        _real("p", "input", "rad/s", "receiver body roll rate (receiver axes)", 0.0),
        _real("q", "input", "rad/s", "receiver body pitch rate (receiver axes)", 0.0),
        _real("r", "input", "rad/s", "receiver body yaw rate (receiver axes)", 0.0),
        _increment("dF_x", "N", "wake force increment along the receiver's x axis (forward), receiver body axes"),
        _increment("dF_y", "N", "wake force increment along the receiver's y axis (starboard), receiver body axes"),
        _increment("dF_z", "N", "wake force increment along the receiver's z axis (down), receiver body axes"),
        _increment("dM_x", "N.m", "wake rolling-moment increment about the receiver's CG, receiver body axes"),
        _increment("dM_y", "N.m", "wake pitching-moment increment about the receiver's CG, receiver body axes"),
        _increment("dM_z", "N.m", "wake yawing-moment increment about the receiver's CG, receiver body axes"),
        _increment("dC_X", "1", "dF_x / (0.5 rho V_tanker^2 S_ref)"),
        _increment("dC_Y", "1", "dF_y / (0.5 rho V_tanker^2 S_ref)"),
        _increment("dC_Z", "1", "dF_z / (0.5 rho V_tanker^2 S_ref)"),
        _increment("dC_l", "1", "dM_x / (0.5 rho V_tanker^2 S_ref b_ref)"),
        _increment("dC_m", "1", "dM_y / (0.5 rho V_tanker^2 S_ref c_ref)"),
        _increment("dC_n", "1", "dM_z / (0.5 rho V_tanker^2 S_ref b_ref)"),
        _increment("dC_l_wing", "1", "the wing's part of dC_l"),
        _increment("dC_l_tail", "1", "the tailplane's part of dC_l"),
        _increment("dC_l_fin", "1", "the fin's part of dC_l"),
        Variable(
            "in_table",
            "output",
            "discrete",
            "Boolean",
            None,
            "true when every lattice point of the receiver lies inside the table's grid box; outside, each "
            "point is clamped to the box and the increments are not to be trusted",
        ),
        _SINGLE_POINT_BY_NAME["V_tanker"],
        Variable(
            "rho",
            "parameter",
            "fixed",
            "Real",
            "kg/m3",
            "air density, kg/m3, of the dynamic pressure 0.5 rho V_tanker^2 and the loads; 0 (the start) = the "
            "density in the meta of the table in use; rho_used is the value in use",
            FROM_TABLE,
        ),
        _SINGLE_POINT_BY_NAME["table"],
        # the CG's distances to the wake's landmarks, the single-point FMU's variables, after the
        # contract's variables so that their value references stay
    )
    + tuple(_SINGLE_POINT_BY_NAME[name] for name in LANDMARK_OUTPUTS)
    + (
        _SINGLE_POINT_BY_NAME["V_tanker_used"],
        Variable(
            "rho_used",
            "calculatedParameter",
            "fixed",
            "Real",
            "kg/m3",
            "air density in use, kg/m3: rho, or the density in the meta of the table in use where rho is 0",
        ),
    )
)

_MODELS = {SINGLE_POINT_MODEL: SINGLE_POINT_VARIABLES, LOADS_MODEL: LOADS_VARIABLES}


def variables_of(model: str) -> tuple:
    """The declared variables of the FMU ``model`` (a model name, e.g. "AARWake")."""
    try:
        return _MODELS[model]
    except KeyError:
        raise KeyError(f"no FMU named {model!r}; known: {', '.join(sorted(_MODELS))}") from None


def names(variables, causality=None, type=None) -> tuple:
    """The names of ``variables`` with the given causality and type (None: any), in declaration order."""
    return tuple(
        v.name
        for v in variables
        if (causality is None or v.causality == causality) and (type is None or v.type == type)
    )


def value_references(variables) -> dict:
    """name -> value reference (the declaration index)."""
    return {v.name: vr for vr, v in enumerate(variables)}


def start_values(variables, meta: dict) -> dict:
    """name -> start of every variable that has one, the table-dependent ones from the table's ``meta``."""
    starts = {}
    for v in variables:
        if v.start_from is not None:
            key, factor = TABLE_STARTS[v.start_from]
            starts[v.name] = factor * float(meta[key])
        elif v.start is not None:
            starts[v.name] = v.start
    return starts


def value_in_use(name: str, value, table_value: float):
    """The value in use of the parameter ``name`` set to ``value``: ``table_value`` (the table's) where it is
    :data:`FROM_TABLE`; else ``value`` if it is a positive finite number; ValueError naming the fix if not."""
    if value == FROM_TABLE:
        return float(table_value)
    if isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0:
        return float(value)
    raise ValueError(
        f"{name} must be {FROM_TABLE:g} (the start: the table's value) or a positive finite number, got {value!r}"
    )


def parity_scale(variable: Variable, V_mps: float, span_m: float, qS_N=None, b_ref_m=None) -> float:
    """The size of ``variable`` (an output with a ``parity_scale``) at airspeed V_mps and tanker span span_m;
    a load's (:data:`RECEIVER_PARITY_SCALES`) needs the receiver's dynamic pressure times S_ref, qS_N, and b_ref_m."""
    if variable.parity_scale is None:
        raise ValueError(f"{variable.name}: no parity_scale is declared (add one beside its declaration)")
    if variable.parity_scale in RECEIVER_PARITY_SCALES:
        if qS_N is None or b_ref_m is None:
            raise ValueError(f"{variable.name}: its parity scale is the receiver's; give qS_N and b_ref_m")
        qS_exp, b_exp, _ = RECEIVER_PARITY_SCALES[variable.parity_scale]
        return qS_N**qS_exp * b_ref_m**b_exp
    v_exp, b_exp, factor, _ = PARITY_SCALES[variable.parity_scale]
    return factor * V_mps**v_exp * span_m**b_exp


def parity_report(variables, got_rows, ref_rows, V_mps: float, span_m: float, qS_N=None, b_ref_m=None) -> dict:
    """The parity rule applied to rows of outputs (one row a pose, one column a variable of
    ``variables``, in their order): name -> (largest |got - ref| / scale, largest |got - ref| /
    allowed), allowed = max(4 ulp of ref, PARITY_RELATIVE x scale); the second is at most 1 where
    the two implementations agree. NaN or infinity where ref is finite counts as infinitely far."""
    scales = [parity_scale(v, V_mps, span_m, qS_N, b_ref_m) for v in variables]
    worst = {v.name: [0.0, 0.0] for v in variables}
    for got, ref in zip(got_rows, ref_rows):
        for v, scale, g, r in zip(variables, scales, got, ref):
            g, r = float(g), float(r)
            diff = 0.0 if g == r else abs(g - r)
            if math.isnan(diff):
                diff = math.inf
            allowed = max(4.0 * math.ulp(r) if math.isfinite(r) else 0.0, PARITY_RELATIVE * scale)
            entry = worst[v.name]
            entry[0] = max(entry[0], diff / scale)
            entry[1] = max(entry[1], diff / allowed)
    return {name: tuple(entry) for name, entry in worst.items()}
