"""A verification run: open the devices, load the profile's curves, measure, report.

:func:`verify_profile` reads the profile, lays out the chart and what each patch should
look like (:mod:`calib.verification.expected`), opens the meter and generator as
``calibrate`` does (:func:`calib.devices.open_devices`), applies the profile's calibration
curves (``vcgt``) while measuring (:func:`calib.video_lut.load_curves`), measures through
the :class:`calib.sequence.Runner` into a journal (``.ti3``, each reading as it arrives)
and returns the :class:`calib.verification.report.VerificationReport`.
"""

from __future__ import annotations

import contextlib
import json
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from calib.errors import CalibError
from calib.specs import DEFAULT_SETTLE_S, DeviceSpec
from calib.verification.charts import Chart, load_chart
from calib.verification.expected import ExpectedPatches, ProfileColour, expected_patches
from calib.verification.lut3d import LUT3D_WHITES, LUT3DThrough, LUT3DVerify
from calib.verification.report import VerificationReport, build_report, gamut_section
from drivers.base import DriverError, PatternGenerator

if TYPE_CHECKING:
    from calib.devices import Devices
    from calib.progress import Progress
    from profiles.icc.profile import ICCProfile

__all__ = ["VerifySpec", "read_verified_profile", "verify_profile"]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class VerifySpec:
    """What a verification measures and how it is judged.

    ``chart`` is a chart name, ``random:N`` or a ``.ti1`` path; ``against`` is
    ``profile`` or a reference space; ``criteria`` a preset name or None; ``formulas``
    the ΔE formulas shown; ``output`` the ``.ti3`` the readings are journalled to
    (default: the profile's name with ``.verify.ti3``).
    """

    profile: Path
    chart: str = "extended"
    against: str = "profile"
    criteria: str | None = "displaycal"
    formulas: tuple[str, ...] = ("2000",)
    output: Path | None = None
    seed: int = 0
    #: ``--lut3d``: the chart is source content shown through this 3-D LUT.
    lut3d: LUT3DVerify | None = None

    @property
    def journal_path(self) -> Path:
        """Get where the readings go."""
        if self.output is not None:
            return self.output
        return self.profile.with_name(self.profile.stem + ".verify.ti3")


def read_verified_profile(path: Path) -> ICCProfile:
    """Read the profile to verify; a one-line error names the file if it cannot be read."""
    from profiles.icc.profile import read_profile

    try:
        profile = read_profile(path)
    except FileNotFoundError:
        raise CalibError(f"{path}: no such profile") from None
    if profile.device_class != "mntr" or profile.colour_space != "RGB ":
        raise CalibError(
            f"{path}: not an RGB display profile (class {profile.device_class.strip()!r}, "
            f"colour space {profile.colour_space.strip()!r})"
        )
    return profile


def _with_curves(
    generator: PatternGenerator, curves: NDArray[np.float64], name: str
) -> PatternGenerator:
    """The generator with the profile's curves loaded (video LUT, X11 ramps or in software)."""
    from calib.video_lut import load_curves
    from drivers.curves import CurvesError
    from drivers.generators.calibrated import max_bit_depth

    try:
        return load_curves(generator, curves, link_bits=max_bit_depth(generator))
    except CurvesError as exc:
        raise CalibError(f"{name}: its vcgt cannot be loaded: {exc}") from None


def _measured_chart(
    chart: Chart, RGB_sent: NDArray[np.float64], whites: int = 0
) -> tuple[NDArray, list[str]]:
    """The RGB to measure: white and black first (the runner's drift and freeze checks
    want them early), then the chart; the sample ids are 1…N in chart order.

    ``whites`` white references are measured even when the chart has a white (their mean
    is the white the readings are relative to: its noise moves every patch alike)."""
    extra = [
        level for level in (1.0, 0.0) if not np.any(np.all(np.abs(RGB_sent - level) < 1e-6, axis=1))
    ]
    if whites:
        extra = [1.0] * whites + [level for level in extra if level != 1.0]
    RGB = np.concatenate([np.full((1, 3), v) for v in extra] + [RGB_sent]) if extra else RGB_sent
    ids = [f"ref{i + 1}" for i in range(len(extra))] + [str(i + 1) for i in range(len(chart))]
    return RGB.reshape(-1, 3), ids


def _new_journal(path: Path, instrument: str, keywords: dict[str, str]) -> Any:
    from profiles.argyll import Ti3Journal, read_ti3
    from profiles.errors import FileFormatError

    if path.exists():
        try:
            complete = read_ti3(path, allow_incomplete=True).complete
        except FileFormatError:
            complete = False
        if not complete:
            raise CalibError(
                f"{path} holds an interrupted measurement: remove it or name another with -o"
            )
        path.unlink()
    return Ti3Journal.create(
        path,
        instrument=instrument,
        description="tristim verification measurements",
        extra_keywords=keywords,
    )


def _measure(
    devices: Devices,
    RGB: NDArray[np.float64],
    ids: list[str],
    journal: Any,
    settle: tuple[float, Any],
    bit_depth: int,
    progress: Progress | None,
) -> NDArray[np.float64]:
    from calib.sequence import MeasuredPatch, Runner
    from calib.timing.order import measuring_order

    def record(patch: MeasuredPatch) -> None:
        journal.append(patch.sample_id, patch.RGB, patch.reading.XYZ_cd_m2)

    settle_time_s, settle_model = settle
    runner = Runner(
        devices.generator,
        devices.meter,
        devices.clock,
        settle_time_s=settle_time_s,
        settle_model=settle_model,
        on_reading=record,
        bit_depth=bit_depth,
    )
    order = measuring_order(RGB, ["verify"] * len(RGB)) if settle_model is not None else None
    if progress is not None:
        with progress(len(RGB)) as update:
            measured = runner.run(RGB, ids, order=order, progress=update)
    else:
        measured = runner.run(RGB, ids, order=order)
    XYZ = np.empty((len(RGB), 3))
    for patch in measured:
        XYZ[patch.index] = patch.reading.XYZ_cd_m2
    return XYZ


def _expected(
    spec: VerifySpec, colour: ProfileColour, chart: Chart, meter: str
) -> tuple[ExpectedPatches, LUT3DThrough | None]:
    """Return the patches to send and their colours: the profile's, a space's or a LUT's."""
    if spec.lut3d is None:
        return expected_patches(colour, chart.RGB, spec.against), None
    through = LUT3DThrough.prepare(spec.lut3d, spec.profile, chart.RGB, meter)
    return through.expected, through


def verify_profile(
    spec: VerifySpec,
    device_spec: DeviceSpec,
    *,
    devices: Devices | None = None,
    progress: Progress | None = None,
    ask: Callable[[str], None] | None = None,
) -> VerificationReport:
    """Measure ``spec``'s chart through the profile's curves; return the report.

    ``devices`` are opened from ``device_spec`` unless given (then driven with
    ``--settle``, or 0.2 s, without a latency measurement). The readings are journalled
    to ``spec.journal_path``; the devices are closed (and the curves unloaded) always.
    """
    from calib.devices import open_devices
    from calib.records import Timing
    from calib.verification.figures import parse_delta_E

    formulas = parse_delta_E(",".join(spec.formulas))
    profile = read_verified_profile(spec.profile)
    colour = ProfileColour(profile, str(spec.profile))
    chart = load_chart(spec.chart, seed=spec.seed)
    expected, through = _expected(spec, colour, chart, device_spec.meter)
    RGB, ids = _measured_chart(chart, expected.RGB_sent, 0 if through is None else LUT3D_WHITES)
    if devices is None:
        devices, timing = open_devices(device_spec, ask=ask)
    else:
        timing = Timing(settle_time_s=device_spec.settle_time_s or DEFAULT_SETTLE_S)
    curves = profile.vcgt if through is None else None  # a LUT holds the vcgt it needs
    notes: list[str] = []
    journal_path = spec.journal_path
    with contextlib.ExitStack() as cleanup:
        cleanup.callback(devices.close)
        if curves is not None:
            from calib.video_lut import describe

            devices.generator = _with_curves(devices.generator, curves, str(spec.profile))
            notes.append(
                f"Calibration    the profile's vcgt ({len(curves)} entries) loaded: "
                f"{describe(devices.generator)}"
            )
        if through is not None:
            through.attach(devices, cleanup)
            notes.extend(through.notes)
        against = spec.against if through is None else through.against
        keywords = {
            "TRISTIM_VERIFY": json.dumps(
                {"profile": str(spec.profile), "chart": chart.name, "against": against}
            )
        }
        journal = _new_journal(journal_path, devices.meter.identity, keywords)
        cleanup.callback(journal.close)
        settle = (timing.settle_time_s, timing.settle_model)
        try:
            XYZ = _measure(devices, RGB, ids, journal, settle, device_spec.bit_depth, progress)
        except DriverError as exc:
            raise CalibError(f"{exc}; the readings so far are in {journal_path}") from exc
        journal.finish()
        instrument = devices.meter.identity
    extra = len(RGB) - len(chart)
    white = XYZ[:extra][np.all(RGB[:extra] >= 1 - 1e-6, axis=1)]
    black = XYZ[:extra][np.all(RGB[:extra] <= 1e-6, axis=1)]
    return build_report(
        names=chart.patch_names,
        chart_RGB=chart.RGB,
        expected=expected,
        measured_XYZ_cd_m2=XYZ[extra:],
        formulas=formulas,
        criteria=spec.criteria,
        white_XYZ_cd_m2=white.mean(axis=0) if len(white) else None,
        black_XYZ_cd_m2=black[0] if len(black) else None,
        title=f"Verification of {spec.profile.name}",
        device=_device_line(device_spec, instrument),
        profile=f"{spec.profile.name} ({profile.description or 'no description'})",
        chart=f"{chart.name} ({len(chart)} patches)",
        against=against,
        gamut=gamut_section(colour, spec.against if through is None else through.gamut_reference),
        measurements=str(journal_path),
        notes=tuple(notes),
    )


def _device_line(spec: DeviceSpec, instrument: str) -> str:
    if spec.meter == "sim":
        return f"{instrument} on the simulated {spec.preset} display"
    return f"{instrument} ({spec.port}), patches by {spec.pattern}"
