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
from calib.specs import SETUP_FIELDS, DeviceSpec, JournalSpec
from drivers.base import DriverError, Reading

if TYPE_CHECKING:
    from calib.adaptive import AdaptiveSpec
    from calib.devices import Devices
    from profiles.argyll import Ti3Journal

__all__ = [
    "ResumeState",
    "check_journal_matches",
    "create_journal",
    "journalled",
    "read_resume_state",
    "setup_json",
]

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


def setup_json(devices: DeviceSpec, timing: Timing) -> str:
    """Return the TRISTIM_SETUP keyword: the devices and the settle timing of the run."""
    setup: dict[str, Any] = {name: getattr(devices, name) for name in SETUP_FIELDS}
    setup["settle_time_s"] = timing.settle_time_s
    setup["settle_model"] = None if timing.settle_model is None else timing.settle_model.as_dict()
    return json.dumps(setup, sort_keys=True)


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
    try:
        setup = json.loads(keywords["TRISTIM_SETUP"])
    except ValueError as exc:
        raise CalibError(f"{path}: TRISTIM_SETUP is not valid JSON ({exc})") from None
    if not isinstance(setup, dict):
        raise CalibError(f"{path}: TRISTIM_SETUP is not a JSON object")
    unknown = sorted(set(setup) - set(SETUP_FIELDS) - set(_TIMING_KEYS))
    if unknown:
        raise CalibError(
            f"{path}: TRISTIM_SETUP has keys no tristim run writes ({', '.join(unknown)}); "
            "the journal was edited or is another tool's"
        )
    done: dict[str, MeasuredPatch] = {}
    for index, sample_id in enumerate(journal.sample_ids):
        X, Y, Z = (float(v) for v in journal.XYZ_cd_m2[index])
        reading = Reading((X, Y, Z), 0.0, 0.0, "journal")
        done[sample_id] = MeasuredPatch(index, sample_id, journal.RGB[index], reading)
    return ResumeState(spec, adaptive, setup, _timing_of(setup, path), done)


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
def journalled(journal: Ti3Journal, devices: Devices, spec: JournalSpec) -> Iterator[None]:
    """Measure into ``journal``: finish it on success, close it and the devices always.

    A :class:`drivers.base.DriverError` (a meter that stops answering, a generator that
    drops) becomes a :class:`CalibError` that says where the readings are and how to resume.
    """
    try:
        yield
        journal.finish()
    except DriverError as exc:
        raise CalibError(
            f"{exc}; the readings so far are in {spec.path}. Resume with: {spec.resume_hint()}"
        ) from exc
    finally:
        with contextlib.suppress(Exception):
            journal.close()
        devices.close()
