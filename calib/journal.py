"""The run's journal: every reading as it arrives, what a resume reads back, the checks.

A journal is an ArgyllCMS ``.ti3`` that :class:`profiles.argyll.Ti3Journal` appends to and
fsyncs reading by reading. Its keywords say how to carry on: ``TRISTIM_PLAN`` (the
:class:`calib.patches.PlanSpec`), ``TRISTIM_ADAPTIVE`` (the
:class:`calib.adaptive.AdaptiveSpec`, adaptive runs only) and ``TRISTIM_SETUP`` (the devices
and the settle timing measured at the start). :func:`journalled` is the one place a run's
journal and devices are closed, and where a meter that stops answering becomes the
one-line error with the command that resumes.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from calib.errors import CalibError
from calib.patches import Plan, PlanSpec
from calib.records import Timing
from calib.sequence import MeasuredPatch
from calib.specs import (
    SETUP_FIELDS,
    CalibrationSpec,
    DeviceSpec,
    FitSpec,
    JournalSpec,
    RunSpecs,
    flag_of,
)
from drivers.base import DriverError, Reading

if TYPE_CHECKING:
    from calib.adaptive import AdaptiveSpec
    from calib.devices import Devices
    from profiles.argyll import Ti3Journal

__all__ = [
    "FIT_FIELDS",
    "ResumeState",
    "check_journal_matches",
    "create_journal",
    "finishing_hint",
    "calibration_json",
    "fit_json",
    "journalled",
    "read_resume_state",
    "resumed_specs",
    "setup_json",
]

#: The FitSpec fields a journal's TRISTIM_FIT records: what the profile of a resumed run is
#: built with (the seed is the devices').
FIT_FIELDS = ("model", "icc_version", "description", "references")

#: The CalibrationSpec fields a journal's TRISTIM_CALIBRATION records (calibrating runs).
CALIBRATION_FIELDS = (
    "calibration",
    "white",
    "luminance",
    "tone",
    "black_output",
    "black_hue",
    "calibration_accuracy",
    "calibration_budget",
)

#: The settle timing's keys in TRISTIM_SETUP.
_TIMING_KEYS = ("settle_time_s", "settle_model")


@dataclass(frozen=True)
class ResumeState:
    """What an interrupted run's journal says: its plan, devices, timing and readings."""

    plan: PlanSpec
    adaptive: AdaptiveSpec | None
    setup: dict[str, Any]
    timing: Timing
    done: dict[str, MeasuredPatch]
    #: TRISTIM_FIT (None in journals written before it was kept).
    fit: dict[str, Any] | None = None
    #: TRISTIM_CALIBRATION (None for a run that did not calibrate).
    calibration: dict[str, Any] | None = None


def setup_json(devices: DeviceSpec, timing: Timing) -> str:
    """Return the TRISTIM_SETUP keyword: the devices and the settle timing of the run."""
    setup: dict[str, Any] = {name: getattr(devices, name) for name in SETUP_FIELDS}
    setup["settle_time_s"] = timing.settle_time_s
    setup["settle_model"] = None if timing.settle_model is None else timing.settle_model.as_dict()
    return json.dumps(setup, sort_keys=True)


def fit_json(fit: FitSpec) -> str:
    """Return the TRISTIM_FIT keyword: the options the profile is built with."""
    values = {name: getattr(fit, name) for name in FIT_FIELDS}
    values["references"] = list(fit.references)
    return json.dumps(values, sort_keys=True)


def calibration_json(calibration: CalibrationSpec) -> str:
    """Return the TRISTIM_CALIBRATION keyword: the target and stopping rule of the run."""
    return json.dumps(
        {name: getattr(calibration, name) for name in CALIBRATION_FIELDS}, sort_keys=True
    )


def read_resume_state(path: Path) -> ResumeState:
    """Read what a resumed run needs from the journal at ``path``."""
    from profiles.argyll import read_ti3

    journal = read_ti3(path, allow_incomplete=True)
    keywords = journal.keywords
    if "TRISTIM_PLAN" not in keywords or "TRISTIM_SETUP" not in keywords:
        raise CalibError(f"{path}: not a tristim journal (no TRISTIM_PLAN/TRISTIM_SETUP keywords)")
    spec = PlanSpec.from_json(keywords["TRISTIM_PLAN"])
    adaptive = None
    if "TRISTIM_ADAPTIVE" in keywords:
        from calib.adaptive import AdaptiveSpec

        adaptive = AdaptiveSpec.from_json(keywords["TRISTIM_ADAPTIVE"])
    setup = _json_object(keywords, "TRISTIM_SETUP", path)
    unknown = sorted(set(setup) - set(SETUP_FIELDS) - set(_TIMING_KEYS))
    if unknown:
        raise CalibError(
            f"{path}: TRISTIM_SETUP has keys no tristim run writes ({', '.join(unknown)}); "
            "the journal was edited or is another tool's"
        )
    fit = _json_object(keywords, "TRISTIM_FIT", path) if "TRISTIM_FIT" in keywords else None
    calibration = None
    if "TRISTIM_CALIBRATION" in keywords:
        calibration = _json_object(keywords, "TRISTIM_CALIBRATION", path)
        unknown = sorted(set(calibration) - set(CALIBRATION_FIELDS))
        if unknown:
            raise CalibError(
                f"{path}: TRISTIM_CALIBRATION has keys no tristim run writes ({', '.join(unknown)})"
            )
    done: dict[str, MeasuredPatch] = {}
    for index, sample_id in enumerate(journal.sample_ids):
        X, Y, Z = (float(v) for v in journal.XYZ_cd_m2[index])
        reading = Reading((X, Y, Z), 0.0, 0.0, "journal")
        done[sample_id] = MeasuredPatch(index, sample_id, journal.RGB[index], reading)
    return ResumeState(spec, adaptive, setup, _timing_of(setup, path), done, fit, calibration)


def _json_object(keywords: dict[str, str], name: str, path: Path) -> dict[str, Any]:
    try:
        value = json.loads(keywords[name])
    except ValueError as exc:
        raise CalibError(f"{path}: {name} is not valid JSON ({exc})") from None
    if not isinstance(value, dict):
        raise CalibError(f"{path}: {name} is not a JSON object")
    return value


def resumed_specs(specs: RunSpecs, state: ResumeState, where: Path) -> RunSpecs:
    """Return the specs a resumed run uses: the journal's devices, seed and fit options.

    Only known keys are read, each checked against its field's type. An option given on
    the command line that differs from the journal's is an error that names both values
    (leaving it out resumes with the journal's).
    """
    devices = _merged(specs.devices, SETUP_FIELDS, state.setup, specs.given, where)
    fit = specs.fit
    if state.fit is not None:
        unknown = sorted(set(state.fit) - set(FIT_FIELDS))
        if unknown:
            raise CalibError(
                f"{where}: TRISTIM_FIT has keys no tristim run writes ({', '.join(unknown)})"
            )
        values = dict(state.fit)
        if isinstance(values.get("references"), list):
            values["references"] = tuple(values["references"])
        fit = _merged(specs.fit, FIT_FIELDS, values, specs.given, where, kind="TRISTIM_FIT")
    calibration = dataclasses.replace(specs.calibration, calibration=False)
    if state.calibration is not None:
        calibration = _merged(
            specs.calibration,
            CALIBRATION_FIELDS,
            state.calibration,
            specs.given,
            where,
            kind="TRISTIM_CALIBRATION",
        )
    seed = devices.seed
    return dataclasses.replace(
        specs,
        calibration=calibration,
        devices=devices,
        plan=dataclasses.replace(specs.plan, seed=seed),
        fit=dataclasses.replace(fit, seed=seed),
    )


def _merged(
    spec: Any,
    names: tuple[str, ...],
    stored: dict[str, Any],
    given: frozenset[str],
    where: Path,
    kind: str = "TRISTIM_SETUP",
) -> Any:
    types = {f.name: str(f.type) for f in dataclasses.fields(spec)}
    values: dict[str, Any] = {}
    for name in names:
        if name not in stored:
            continue
        value = _checked(name, stored[name], types[name], where, kind)
        asked = getattr(spec, name)
        if name in given and asked != value:
            flag = flag_of(name)
            raise CalibError(
                f"{where} was measured with {flag} {_shown(value)}, but the command line "
                f"says {flag} {_shown(asked)}: leave {flag} out to resume the run as it "
                "began, or start a new run"
            )
        values[name] = value
    return dataclasses.replace(spec, **values)


def _shown(value: Any) -> str:
    if isinstance(value, tuple):
        return ",".join(str(v) for v in value)
    return str(value)


def _checked(name: str, value: Any, annotation: str, where: Path, kind: str) -> Any:
    """Return ``value`` if it fits the field's annotation, else raise a one-line error."""
    parts = [p.strip() for p in annotation.split("|")]
    if value is None and "None" in parts:
        return value
    for part in parts:
        if isinstance(value, bool) != (part == "bool"):
            continue
        if part == "float" and isinstance(value, int | float):
            return float(value)
        if part in ("str", "int", "bool") and type(value).__name__ == part:
            return value
        text_tuple = isinstance(value, tuple) and all(isinstance(v, str) for v in value)
        if part.startswith("tuple[str") and text_tuple:
            return value
    raise CalibError(
        f"{where}: {kind} {name} is {json.dumps(value)}, not a {annotation.replace(' ', '')}"
    )


def _timing_of(setup: dict[str, Any], path: Path) -> Timing:
    from calib.specs import DEFAULT_SETTLE_S
    from calib.timing.settle import SettleModel

    settle_time_s = setup.get("settle_time_s", DEFAULT_SETTLE_S)
    if isinstance(settle_time_s, bool) or not isinstance(settle_time_s, int | float):
        raise CalibError(f"{path}: TRISTIM_SETUP settle_time_s is not a number")
    values = setup.get("settle_model")
    model = None
    if values is not None:
        names = {f.name for f in dataclasses.fields(SettleModel)}
        if (
            not isinstance(values, dict)
            or set(values) != names
            or not all(isinstance(v, int | float) for v in values.values())
        ):
            wanted = ", ".join(sorted(names))
            raise CalibError(f"{path}: TRISTIM_SETUP settle_model must have the numbers {wanted}")
        model = SettleModel.from_dict(values)
    return Timing(settle_time_s=float(settle_time_s), settle_model=model)


def check_journal_matches(plan: Plan, done: dict[str, MeasuredPatch], path: Path) -> None:
    """Raise if the journal holds a patch the plan does not have (another run's journal)."""
    ids = plan.sample_ids
    for sample_id, patch in done.items():
        if sample_id not in ids:
            raise CalibError(f"{path}: patch {sample_id} is not in the run's plan")
        expected = plan.RGB[ids.index(sample_id)]
        if not np.allclose(expected, patch.RGB, atol=1e-4):
            raise CalibError(
                f"{path}: patch {sample_id} has RGB {tuple(patch.RGB)} but the plan says "
                f"{tuple(expected)}; the journal belongs to another run"
            )


def create_journal(spec: JournalSpec, *, instrument: str, keywords: dict[str, str]) -> Ti3Journal:
    """Open the run's journal: the one to resume, or a new one (a finished one is replaced)."""
    from profiles.argyll import Ti3Journal

    if spec.resume is not None:
        return Ti3Journal.open_existing(spec.path)
    _make_room(spec)
    return Ti3Journal.create(
        spec.path,
        instrument=instrument,
        description="tristim measurement journal",
        extra_keywords=keywords,
    )


def _make_room(spec: JournalSpec) -> None:
    """Remove a finished journal at the journal's path; refuse to touch an interrupted one."""
    path = spec.path
    if not path.parent.is_dir():
        raise CalibError(
            f"{path}: cannot write the journal: the folder {path.parent} does not exist"
        )
    if not path.exists():
        return
    from profiles.argyll import read_ti3
    from profiles.errors import FileFormatError

    try:
        complete = read_ti3(path, allow_incomplete=True).complete
    except FileFormatError:
        complete = False
    if not complete:
        raise CalibError(
            f"{path} holds an interrupted run: resume it with calib {spec.command} --resume "
            f"{path} -o {spec.output}, or remove it (or name another with --journal)"
        )
    path.unlink()


@contextlib.contextmanager
def finishing_hint(spec: JournalSpec) -> Iterator[None]:
    """Turn an :class:`OSError` after the measurement into the command that finishes the job.

    The journal is finished by then, so ``--resume`` of it fits and writes without
    measuring again.
    """
    try:
        yield
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename and str(exc.filename) not in str(exc) else ""
        raise CalibError(
            f"{where}{exc}; every reading is in {spec.path}. Finish with: {spec.resume_hint()}"
        ) from exc


@contextlib.contextmanager
def journalled(
    journal: Ti3Journal, devices: Devices, spec: JournalSpec, *, finish: bool = True
) -> Iterator[None]:
    """Measure into ``journal``: finish it on success, close it and the devices always.

    With ``finish`` False (a phase that more measuring follows) both stay open on success.
    A :class:`drivers.base.DriverError` (a meter that stops answering, a generator that
    drops) becomes a :class:`CalibError` that says where the readings are and how to resume.
    """
    ok = False
    try:
        yield
        if finish:
            journal.finish()
        ok = True
    except DriverError as exc:
        raise CalibError(
            f"{exc}; the readings so far are in {spec.path}. Resume with: {spec.resume_hint()}"
        ) from exc
    finally:
        if finish or not ok:
            with contextlib.suppress(Exception):
                journal.close()
            devices.close()
