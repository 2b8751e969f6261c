"""Patch sets: pure functions returning (N, 3) normalised RGB in [0, 1].

``PATCH_SET_METHODS`` maps a name to its generator; :func:`make_patch_set` is
the one dispatcher. :func:`make_plan` combines them into the fitting and
verification sets a calibration measures.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError

if TYPE_CHECKING:
    from calib.sequence import MeasuredPatch

__all__ = [
    "grown_plan",
    "plan_readings",
    "PATCH_SET_METHODS",
    "Plan",
    "PlanSpec",
    "make_patch_set",
    "grow_plan_for_lut",
    "lut_plan_fit_patches",
    "make_plan",
    "patch_set_black",
    "patch_set_grey_ramp",
    "patch_set_primary_ramps",
    "patch_set_space_filling",
    "patch_set_verification",
    "patch_set_white",
]


def patch_set_white(count: int = 1, **_: object) -> NDArray[np.float64]:
    """Return ``count`` white patches (RGB = 1)."""
    return np.ones((count, 3))


def patch_set_black(count: int = 1, **_: object) -> NDArray[np.float64]:
    """Return ``count`` black patches (RGB = 0)."""
    return np.zeros((count, 3))


def patch_set_grey_ramp(count: int = 9, **_: object) -> NDArray[np.float64]:
    """Return a neutral ramp of ``count`` steps strictly between black and white."""
    levels = np.linspace(0.0, 1.0, count + 2)[1:-1]
    return np.repeat(levels[:, None], 3, axis=1)


def patch_set_primary_ramps(count: int = 6, **_: object) -> NDArray[np.float64]:
    """Return ramps of R, G and B alone, ``count`` steps each, ending at full drive."""
    levels = np.linspace(0.0, 1.0, count + 1)[1:]
    out = np.zeros((3 * count, 3))
    for channel in range(3):
        out[channel * count : (channel + 1) * count, channel] = levels
    return out


def patch_set_space_filling(count: int = 32, *, seed: int = 0, **_: object) -> NDArray[np.float64]:
    """Return ``count`` scrambled-Sobol points filling the RGB cube.

    A power of two keeps the Sobol sequence balanced; other counts take the
    first ``count`` points.
    """
    from scipy.stats import qmc

    if count <= 0:
        return np.zeros((0, 3))
    sampler = qmc.Sobol(d=3, scramble=True, seed=seed)
    m = int(np.ceil(np.log2(max(count, 2))))
    return sampler.random_base2(m)[:count]


def patch_set_verification(count: int = 32, *, seed: int = 0, **_: object) -> NDArray[np.float64]:
    """Return a verification set spread evenly over the RGB cube.

    Drawn independently of the fitting set (another Sobol scramble), so its
    error estimates the error on any new colour of the cube. Weighting it
    toward neutrals would make the held-out figure describe neutrals only.
    """
    return patch_set_space_filling(count, seed=10_000 + seed)


PATCH_SET_METHODS: dict[str, Callable[..., NDArray[np.float64]]] = {
    "white": patch_set_white,
    "black": patch_set_black,
    "grey": patch_set_grey_ramp,
    "primaries": patch_set_primary_ramps,
    "space-filling": patch_set_space_filling,
    "verification": patch_set_verification,
}


def make_patch_set(method: str, count: int, **kwargs: object) -> NDArray[np.float64]:
    """Return the patch set ``method`` with ``count`` patches."""
    if method not in PATCH_SET_METHODS:
        raise CalibError(
            f"unknown patch set {method!r}: choose one of {', '.join(PATCH_SET_METHODS)}"
        )
    if count < 0:
        raise CalibError(f"patch count for {method!r} must be ≥ 0, got {count}")
    return PATCH_SET_METHODS[method](count, **kwargs)


@dataclass(frozen=True)
class PlanSpec:
    """What a plan is made of; stored in the journal so a run can resume."""

    grey_steps: int = 9
    ramp_steps: int = 6
    space_filling: int = 32
    verification: int = 32
    seed: int = 0
    white_repeats: int = 2
    black_repeats: int = 2
    chart: str | None = None
    grow_for_lut: bool = False
    grey_levels: tuple[float, ...] = ()  # the grey ramp's levels, when not ``grey_steps``
    #: The most fitting patches the plan grows to for the LUT model (None: as many as
    #: :func:`lut_plan_fit_patches` gives for the display's mixing error).
    lut_fit_patches: int | None = None

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> PlanSpec:
        try:
            fields = json.loads(text)
            if isinstance(fields, dict) and isinstance(fields.get("grey_levels"), list):
                fields["grey_levels"] = tuple(float(v) for v in fields["grey_levels"])
            return cls(**fields)
        except (TypeError, ValueError) as exc:
            raise CalibError(f"the journal's plan description is not valid: {exc}") from None


@dataclass(frozen=True)
class Plan:
    """Patches to measure, in order, with their roles (``fit`` or ``verify``)."""

    spec: PlanSpec
    RGB: NDArray[np.float64]
    roles: tuple[str, ...]

    @property
    def sample_ids(self) -> list[str]:
        return [str(i + 1) for i in range(len(self.RGB))]

    def __len__(self) -> int:
        return len(self.RGB)

    def mask(self, role: str) -> NDArray[np.bool_]:
        return np.array([r == role for r in self.roles])


def make_plan(spec: PlanSpec | None = None) -> Plan:
    """Build the calibration plan: white, black, ramps, space filling, then verification.

    With ``spec.chart`` (a .ti1), the plan is that chart's patches, all fitted.

    White and black are measured at the start (and white again at the end of
    the fitting set) so that drift shows up as a difference between them.
    """
    spec = spec or PlanSpec()
    if spec.chart is not None:
        from profiles.argyll import read_ti1

        chart_RGB = read_ti1(spec.chart).RGB
        if len(chart_RGB) == 0:
            raise CalibError(f"{spec.chart}: the chart has no patches (NUMBER_OF_SETS 0)")
        return Plan(spec, chart_RGB, ("fit",) * len(chart_RGB))
    fit = [
        make_patch_set("white", spec.white_repeats - 1 if spec.white_repeats > 1 else 1),
        make_patch_set("black", spec.black_repeats),
        make_patch_set("primaries", spec.ramp_steps),
        (
            np.repeat(np.asarray(spec.grey_levels, dtype=np.float64)[:, None], 3, axis=1)
            if spec.grey_levels
            else make_patch_set("grey", spec.grey_steps)
        ),
        make_patch_set("space-filling", spec.space_filling, seed=spec.seed),
    ]
    if spec.white_repeats > 1:
        fit.append(make_patch_set("white", 1))
    fit_RGB = np.vstack(fit)
    verify_RGB = make_patch_set("verification", spec.verification, seed=spec.seed)
    RGB = np.vstack([fit_RGB, verify_RGB])
    roles = ("fit",) * len(fit_RGB) + ("verify",) * len(verify_RGB)
    return Plan(spec, RGB, roles)


#: Fitting patches a fixed plan grows to when the display's channels do not add.
LUT_PLAN_FIT_PATCHES = 128

#: ... and when they miss adding by less than :data:`STRONG_MIXING_ERROR` (mild crosstalk).
MILD_LUT_PLAN_FIT_PATCHES = 96

#: The mixing error (:func:`calib.model.checks.worst_mixing_error`) from which the LUT
#: gets :data:`LUT_PLAN_FIT_PATCHES` rather than :data:`MILD_LUT_PLAN_FIT_PATCHES`.
STRONG_MIXING_ERROR = 0.10


#: The most fitting patches a calibrating run's plan grows to for the LUT model: the fewest
#: with :data:`calib.model.lut.LUT_FEW_PATCHES` (100) distinct ones, the plan's white and
#: black being read twice each, so the LUT fit does not warn of too few patches. Fewer than
#: :data:`LUT_PLAN_FIT_PATCHES` keeps the whole run under ``dispcal -ql``'s calibration
#: alone on a WOLED (``docs/calibration.md``).
CALIBRATING_LUT_PLAN_FIT_PATCHES = 102


def lut_plan_fit_patches(mixing_error: float) -> int:
    """Return the fitting patches a grown plan has at a display's mixing error (0.05 = 5 %).

    The LUT corrects what the matrix model underneath it misses, which grows with how far
    the channels are from adding: on the simulated displays a 5 % crosstalk's LUT profile
    is 0.155-0.162 ΔE2000 off the truth with 96 fitting patches and 0.149-0.153 with 128,
    a 33 % WOLED's 0.22-0.25 and 0.21-0.22 (``docs/benchmarks.md``).

    >>> lut_plan_fit_patches(0.05), lut_plan_fit_patches(0.33)
    (96, 128)
    """
    return (
        LUT_PLAN_FIT_PATCHES if mixing_error >= STRONG_MIXING_ERROR else MILD_LUT_PLAN_FIT_PATCHES
    )


def grow_plan_for_lut(plan: Plan, mixing_error: float | None) -> Plan:
    """Return the plan with more space-filling patches when the display is not additive.

    With ``plan.spec.grow_for_lut`` (a fixed plan whose size the user did not choose) and
    readings that show the channels do not add (``mixing_error`` over
    :data:`calib.model.checks.ADDITIVITY_TOLERANCE`; None when the readings cannot tell
    yet), the fitting set grows to :func:`lut_plan_fit_patches`, continuing the same Sobol
    sequence, appended after the verification set (so the patches already planned keep
    their sample ids), at most to ``plan.spec.lut_fit_patches``. Otherwise the plan is
    returned as is.
    """
    from calib.model.checks import ADDITIVITY_TOLERANCE

    spec = plan.spec
    fitting = int(plan.mask("fit").sum())
    if mixing_error is None or mixing_error <= ADDITIVITY_TOLERANCE:
        return plan
    wanted = lut_plan_fit_patches(mixing_error)
    if spec.lut_fit_patches is not None:
        wanted = min(wanted, spec.lut_fit_patches)
    if (
        not spec.grow_for_lut
        or spec.chart is not None
        or fitting >= wanted
        or len(plan) > len(make_plan(spec))  # grown already
    ):
        return plan
    extra = wanted - fitting
    more = make_patch_set("space-filling", spec.space_filling + extra, seed=spec.seed)
    RGB = np.vstack([plan.RGB, more[spec.space_filling :]])
    return Plan(spec, RGB, plan.roles + ("fit",) * extra)


def plan_readings(
    plan: Plan, by_id: dict[str, MeasuredPatch]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The plan's patches read so far (in plan order): RGB (K, 3), XYZ (K, 3) cd/m²."""
    ids = [i for i in plan.sample_ids if i in by_id]
    RGB = np.array([by_id[i].RGB for i in ids]).reshape(-1, 3)
    XYZ = np.array([by_id[i].reading.XYZ_cd_m2 for i in ids]).reshape(-1, 3)
    return RGB, XYZ


def grown_plan(plan: Plan, by_id: dict[str, MeasuredPatch]) -> Plan:
    """The plan, grown for the LUT model once the readings show the channels do not add."""
    from calib.model.checks import worst_mixing_error

    if not plan.spec.grow_for_lut:
        return plan
    return grow_plan_for_lut(plan, worst_mixing_error(*plan_readings(plan, by_id)))
