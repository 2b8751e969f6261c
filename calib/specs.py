"""What a run was asked to do: frozen specs, built field by field from the command's options.

A command's options split into four specs, each read by one stage and never written back:

* :class:`DeviceSpec`: which meter and pattern generator to open, and how to drive them;
* :class:`JournalSpec`: where the readings are journalled, what is resumed, what the run
  writes (named in the resume hint);
* :class:`PlanChoice`: the fixed plan or the adaptive run (:class:`calib.patches.PlanSpec`,
  :class:`calib.adaptive.AdaptiveSpec`);
* :class:`FitSpec`: the model, the profile and the gamut references.

:func:`specs_from_options` builds all four from a mapping of option names and raises
:class:`TypeError` for a name no spec knows, so an option cannot be dropped silently.
What a run measures on the way (the settle model, the reading time) is returned by the
stage that measures it (:class:`calib.records.Timing`), not stored here.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from calib.errors import CalibError

if TYPE_CHECKING:
    from calib.adaptive import AdaptiveSpec
    from calib.calibration.targets import Target
    from calib.patches import PlanSpec

__all__ = [
    "ADAPTIVE_BUDGET",
    "ADAPTIVE_VERIFY",
    "CalibrationSpec",
    "DeviceSpec",
    "FitSpec",
    "JournalSpec",
    "PlanChoice",
    "RunSpecs",
    "flag_of",
    "readable",
    "run_specs",
    "specs_from_options",
]

#: Adaptive runs: the patch budget and verification set when not given. 8 held-out
#: patches: with the latency measurement's 12 readings and the start set's 22 + 2 (4 of
#: them the latency's), 40 readings in all on an additive display (docs/adaptive.md).
ADAPTIVE_BUDGET = 300
ADAPTIVE_VERIFY = 8

#: The settle wait the runner uses until one is measured or given, s.
DEFAULT_SETTLE_S = 0.2


@dataclass(frozen=True)
class DeviceSpec:
    """The meter, the pattern generator and how they are driven.

    ``settle_time_s`` is what ``--settle`` gave; ``None`` asks to measure the display's
    response when the devices open (not on a resume, which keeps the journal's timing).
    ``stop_after``/``stop_kind`` make the simulated meter stop answering after that many
    readings (the hidden ``--sim-stop-after`` option the resume tests use). ``sim_noise``
    is the simulated meter's noise (``--sim-noise``, :func:`drivers.sim.presets.parse_meter_noise`);
    ``sim_luminance_cd_m2`` the simulated display's full-field white (``--sim-luminance``,
    :func:`drivers.sim.presets.with_white_luminance`; ``None`` keeps the preset's).
    """

    meter: str = "sim"
    port: str | None = None
    pattern: str = "auto"
    preset: str = "ips"
    seed: int = 0
    bit_depth: int = 8
    settle_time_s: float | None = None
    listen: str | None = None
    connect: str | None = None
    window_percent: float = 100.0
    background: float = 0.0
    windowed: bool = False
    window_screen: str | None = None
    window_geometry: str | None = None
    generator_timeout_s: float = 30.0
    stop_after: int | None = None
    stop_kind: str = "unplug"
    sim_noise: str = "default"
    sim_luminance_cd_m2: float | None = None

    @property
    def measure_settle(self) -> bool:
        """Whether the settle wait is to be measured (no ``--settle`` given)."""
        return self.settle_time_s is None


#: The DeviceSpec fields a journal's TRISTIM_SETUP records, so a resume drives the same
#: devices the same way (with the timing measured at the start, kept beside them).
SETUP_FIELDS = (
    "meter",
    "port",
    "pattern",
    "preset",
    "seed",
    "bit_depth",
    "listen",
    "connect",
    "window_percent",
    "background",
    "windowed",
    "window_screen",
    "window_geometry",
    "sim_noise",
    "sim_luminance_cd_m2",
)


@dataclass(frozen=True)
class JournalSpec:
    """Where the readings go as they arrive, and what a resume hint tells to run."""

    output: Path = Path("display.icc")
    journal: Path | None = None
    resume: Path | None = None
    #: The command running (``calibrate`` or ``measure``).
    command: str = "calibrate"

    @property
    def path(self) -> Path:
        """Return where the journal of the run goes."""
        if self.resume is not None:
            return self.resume
        if self.journal is not None:
            return self.journal
        return self.output.with_name(self.output.stem + ".journal.ti3")

    def resume_hint(self) -> str:
        """Return the command line that continues this run."""
        return f"calib {self.command} --resume {self.path} -o {self.output}"


@dataclass(frozen=True)
class PlanChoice:
    """The fixed plan's sizes, or the adaptive run's target and budgets."""

    patches: int | None = None
    ramp_steps: int = 6
    grey_steps: int = 9
    verify: int | None = None
    accuracy: float | None = None
    time_budget_s: float | None = None
    chart: Path | None = None
    seed: int = 0

    @property
    def adaptive(self) -> bool:
        """Whether the run measures adaptively (``--accuracy`` or ``--time-budget``)."""
        return (self.accuracy is not None or self.time_budget_s is not None) and not self.chart

    def plan_spec(self, *, calibrating: bool = False) -> PlanSpec:
        """Return the fixed plan's :class:`calib.patches.PlanSpec`.

        ``calibrating``: its grey ramp at the calibration's levels, so the last pass's greys
        serve as its greys, and the LUT plan grown to at most
        :data:`~calib.patches.CALIBRATING_LUT_PLAN_FIT_PATCHES` fitting patches, so that the whole
        run (latency, calibration and profile) takes fewer readings than ``dispcal -ql``'s
        calibration alone (``docs/calibration.md``)."""
        from calib.calibration.reuse import CALIBRATION_GREY_LEVELS
        from calib.patches import CALIBRATING_LUT_PLAN_FIT_PATCHES, PlanSpec

        return PlanSpec(
            grey_steps=self.grey_steps,
            ramp_steps=self.ramp_steps,
            space_filling=32 if self.patches is None else self.patches,
            verification=32 if self.verify is None else self.verify,
            grow_for_lut=self.patches is None and self.chart is None,
            seed=self.seed,
            chart=None if self.chart is None else str(self.chart),
            grey_levels=CALIBRATION_GREY_LEVELS if calibrating and self.chart is None else (),
            lut_fit_patches=CALIBRATING_LUT_PLAN_FIT_PATCHES if calibrating else None,
        )

    def adaptive_spec(self) -> AdaptiveSpec:
        """Return the adaptive run's :class:`calib.adaptive.AdaptiveSpec`."""
        from calib.adaptive import AdaptiveSpec

        return AdaptiveSpec(
            accuracy_dE=self.accuracy,
            max_patches=ADAPTIVE_BUDGET if self.patches is None else self.patches,
            time_budget_s=self.time_budget_s,
            verification=ADAPTIVE_VERIFY if self.verify is None else self.verify,
            seed=self.seed,
        )


@dataclass(frozen=True)
class FitSpec:
    """The model to fit, the profile to write and the gamut references to report.

    A description from bytes that are not UTF-8 (a Latin-1 terminal, a file name) is
    checked when the spec is made, before anything is measured: see :func:`readable`.
    """

    model: str = "auto"
    icc_version: int = 2
    description: str | None = None
    references: tuple[str, ...] = ("srgb",)
    seed: int = 0

    def __post_init__(self) -> None:
        if self.description is not None:
            object.__setattr__(self, "description", readable(self.description))


@dataclass(frozen=True)
class CalibrationSpec:
    """What the calibration aims at (``--white``, ``--luminance``, ``--tone``,
    ``--black-output``) and when its refinement stops (``--calibration-accuracy``,
    ``--calibration-budget``). ``calibration`` False (``--no-calibration``) profiles
    the display as it is; the library's default, while the command's is to calibrate.
    ``black_hue`` is ``--black-hue``'s share, −1 for ``auto`` (dispcal's automatic ``-k``,
    :data:`calib.calibration.targets.AUTO_BLACK_HUE`), the command's default too.
    """

    calibration: bool = False
    white: str = "D65"
    luminance: str = "native"
    tone: str = "gamma-advertised:2.2"
    black_output: float = 1.0
    black_hue: float = -1.0  # AUTO_BLACK_HUE
    calibration_accuracy: float = 0.5
    calibration_budget: int = 31

    def target(self) -> Target:
        """Return the parsed target (a :class:`calib.errors.CalibError` for a bad one)."""
        from calib.calibration.targets import parse_target

        return parse_target(
            self.white, self.luminance, self.tone, self.black_output, self.black_hue
        )

    @property
    def active(self) -> bool:
        """Whether the run calibrates (asked to, with a target that changes anything)."""
        return self.calibration and self.target().calibrates

    def check(self) -> None:
        """Refuse a target or stopping rule that makes no sense, before anything is measured."""
        if not self.calibration:
            return
        self.target()
        if not (0.0 < self.calibration_accuracy <= 20.0):
            raise CalibError(
                f"--calibration-accuracy {self.calibration_accuracy:g}: must be above 0"
            )
        from calib.calibration.refine import FIRST_PASS_EXTRA_WHITES, REFINE_LEVELS

        first_pass = len(REFINE_LEVELS) + FIRST_PASS_EXTRA_WHITES
        if self.calibration_budget < first_pass:  # the curves kept are measured ones
            raise CalibError(
                f"--calibration-budget {self.calibration_budget}: a refinement pass reads "
                f"{first_pass} greys through the curves (the curves kept are always "
                f"measured ones); give {first_pass} or more (default 31, two passes)"
            )


def readable(text: str) -> str:
    """Return ``text`` with each byte that was not UTF-8 read as Latin-1.

    Python hands undecodable bytes of the command line and of file names over as lone
    surrogates (U+DC80–U+DCFF, PEP 383), which no profile text can encode; this turns each
    back into the Latin-1 character of its byte, the likeliest reading of such a byte.

    >>> readable("caf\\udce9")
    'café'
    >>> readable("plain")
    'plain'
    """
    return "".join(chr(ord(c) - 0xDC00) if 0xDC80 <= ord(c) <= 0xDCFF else c for c in text)


@dataclass(frozen=True)
class RunSpecs:
    """The four specs of one run."""

    devices: DeviceSpec = field(default_factory=DeviceSpec)
    journal: JournalSpec = field(default_factory=JournalSpec)
    plan: PlanChoice = field(default_factory=PlanChoice)
    fit: FitSpec = field(default_factory=FitSpec)
    calibration: CalibrationSpec = field(default_factory=CalibrationSpec)
    #: The fields whose options were given on the command line (not defaults): a resume
    #: refuses one that conflicts with the journal's (:func:`calib.journal.resumed_specs`).
    given: frozenset[str] = frozenset()


#: Which option goes to which spec (the option's name is the field's, but for these).
_RENAMED = {"sim_stop_after": "stop_after", "sim_stop_kind": "stop_kind"}


def specs_from_options(
    options: Mapping[str, Any], *, given: Iterable[str] = (), **overrides: Any
) -> RunSpecs:
    """Build the run's specs from option names (click's), field by field.

    Every name must belong to a spec (or be one the command handles itself and left out);
    an unknown name raises :class:`TypeError`, as a mistyped keyword argument does. A
    name several specs share (``seed``) goes to each of them. ``given`` names the options
    the user gave (click's parameter source is the command line).

    >>> specs = specs_from_options({"preset": "woled", "accuracy": 0.5, "seed": 3})
    >>> specs.devices.preset, specs.plan.adaptive, specs.fit.seed
    ('woled', True, 3)
    >>> specs_from_options({"presett": "woled"})
    Traceback (most recent call last):
    TypeError: unknown run option 'presett'
    """
    targets = {
        "devices": {f.name for f in dataclasses.fields(DeviceSpec)},
        "journal": {f.name for f in dataclasses.fields(JournalSpec)},
        "plan": {f.name for f in dataclasses.fields(PlanChoice)},
        "fit": {f.name for f in dataclasses.fields(FitSpec)},
        "calibration": {f.name for f in dataclasses.fields(CalibrationSpec)},
    }
    values: dict[str, dict[str, Any]] = {name: {} for name in targets}
    for key, value in {**options, **overrides}.items():
        name = _RENAMED.get(key, key)
        owners = [spec for spec, names in targets.items() if name in names]
        if not owners:
            raise TypeError(f"unknown run option {key!r}")
        for owner in owners:
            values[owner][name] = value
    return RunSpecs(
        devices=DeviceSpec(**values["devices"]),
        journal=JournalSpec(**values["journal"]),
        plan=PlanChoice(**values["plan"]),
        fit=FitSpec(**values["fit"]),
        calibration=CalibrationSpec(**values["calibration"]),
        given=frozenset(_RENAMED.get(name, name) for name in given),
    )


#: The command-line flag of a spec field, where it is not ``--`` + the name with dashes.
FLAGS = {
    "preset": "--display",
    "window_percent": "--patch-size",
    "generator_timeout_s": "--generator-timeout",
    "references": "--vs",
    "settle_time_s": "--settle",
    "time_budget_s": "--time-budget",
    "sim_luminance_cd_m2": "--sim-luminance",
}


def flag_of(name: str) -> str:
    """Return the command-line flag that sets the spec field ``name``.

    >>> flag_of("preset"), flag_of("icc_version")
    ('--display', '--icc-version')
    """
    return FLAGS.get(name, "--" + name.replace("_", "-"))


def run_specs(**options: Any) -> RunSpecs:
    """Build the run's specs from keyword options (:func:`specs_from_options`).

    >>> run_specs(output=Path("woled.icc"), preset="woled").journal.path.name
    'woled.journal.ti3'
    """
    return specs_from_options(options)
