"""``calib verify --lut3d``: measure patches shown through a video 3-D LUT.

The chart's values are source code values (``--source``, as ``--against rec709`` treats
them). Each is shown as LUT(patch): applied in software by the generator
(:class:`drivers.generators.lut3d.SoftwareLUT3D`, tetrahedral, at the link's depth) or,
on the built-in simulator, by the simulated display's LUT box
(:meth:`drivers.sim.display.SimulatedDisplay.load_lut3d`). The colour expected of each is
exactly what ``calib lut3d`` built the LUT to reproduce
(:func:`calib.lut3d.build.source_mapping`: the source decode with the chosen tone and the
display's black, the white handling and the intent), before gamut mapping; colours the
display cannot show are flagged out of gamut, as ``--against`` flags them.

Expected and measured colours are both taken relative to the white the source's white
code value gives (the measured one through the LUT, the expected one by the mapping), so
``--white source`` compares the colours under their own white and the white's own error
is the report's white ΔE2000 (against the white the LUT should show).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from calib.errors import CalibError
from calib.verification.expected import ExpectedPatches

if TYPE_CHECKING:
    from calib.devices import Devices
    from calib.lut3d.build import SourceMapping
    from profiles.lut3d import LUT3D

__all__ = [
    "LUT3D_PATHS",
    "LUT3D_WHITES",
    "LUT3DThrough",
    "LUT3DVerify",
    "lut3d_expected",
    "read_verified_lut",
]

#: Where the LUT is applied: by the generator in software, or in the simulated display.
LUT3D_PATHS = ("software", "display")

#: White references measured (their mean is the white the readings are relative to).
LUT3D_WHITES = 4


@dataclass(frozen=True)
class LUT3DVerify:
    """What ``--lut3d`` asks: the LUT file, where it is applied and what it was built for.

    ``source``, ``tone`` (None: ``bt1886``, or a profile source's own curves), ``white``,
    ``intent`` and ``input_range`` are those ``calib lut3d`` built the LUT with.
    """

    path: Path
    source: str = "rec709"
    tone: str | None = None
    white: str = "native"
    intent: str = "relative"
    input_range: str = "full"
    where: str = "software"


def read_verified_lut(path: Path) -> LUT3D:
    """Read the LUT to verify through; one-line errors for a missing, bad or unusable file."""
    from profiles.lut3d import LUT3DError, read_lut3d

    if not path.is_file():
        raise CalibError(f"--lut3d {path}: no such file")
    try:
        lut = read_lut3d(path)
    except LUT3DError as exc:
        raise CalibError(str(exc)) from None
    if lut.domain_min != (0.0, 0.0, 0.0) or lut.domain_max != (1.0, 1.0, 1.0):
        raise CalibError(
            f"{path}: domain {lut.domain_min}..{lut.domain_max} is not 0..1: calib verify "
            "sends video code values on 0..1 (a shaper or log LUT cannot be verified so)"
        )
    return lut


def _mapping(spec: LUT3DVerify, profile: Path) -> SourceMapping:
    from calib.lut3d.build import LUT3DSpec, source_mapping

    return source_mapping(
        LUT3DSpec(
            profile,
            source=spec.source,
            tone=spec.tone,
            white=spec.white,
            intent=spec.intent,
            input_range=spec.input_range,
        )
    )


def lut3d_expected(mapping: SourceMapping, chart_RGB: ArrayLike) -> ExpectedPatches:
    """Return the patches to send and their expected colours.

    The chart's values are the source's levels, black 0 to white 1: sent as they are in
    full range, as 16..235 of 255 in video range (``--input-range video``).
    """
    from calib.lut3d.spaces import adaptation_to_PCS, to_range
    from calib.verification.figures import measured_to_PCS

    code = to_range(np.asarray(chart_RGB, dtype=np.float64).reshape(-1, 3), mapping.input_range)
    PCS = mapping.code_to_PCS(code)
    white_PCS = mapping.code_to_PCS(to_range(np.ones((1, 3)), mapping.input_range))[0]
    outside = ~np.asarray(mapping.display_inside(PCS), dtype=bool)
    display = mapping.display
    chad = display.profile.chad
    if chad is None:
        chad = adaptation_to_PCS(display.white_XYZ())
    white = np.linalg.solve(np.asarray(chad, dtype=np.float64), white_PCS)
    return ExpectedPatches(code.copy(), measured_to_PCS(PCS, white_PCS), outside, white / white[1])


def _simulated_display(generator: Any) -> Any:
    """Return the simulated display behind ``generator`` (through its wrappers), or None."""
    for _ in range(8):
        display = getattr(generator, "display", None)
        if display is not None and hasattr(display, "load_lut3d"):
            return display
        generator = getattr(generator, "generator", None)
        if generator is None:
            return None
    return None


@dataclass(frozen=True, eq=False)
class LUT3DThrough:
    """A LUT read and checked, its expected patches, and how it is put in the patches' way."""

    spec: LUT3DVerify
    lut: LUT3D
    mapping: SourceMapping
    expected: ExpectedPatches
    notes: list[str] = field(default_factory=list)

    @classmethod
    def prepare(
        cls, spec: LUT3DVerify, profile: Path, chart_RGB: ArrayLike, meter: str
    ) -> LUT3DThrough:
        """Check ``spec`` against the devices, read the LUT and lay out the expected colours."""
        if spec.where not in LUT3D_PATHS:
            raise CalibError(f"--lut3d-in {spec.where}: choose one of {', '.join(LUT3D_PATHS)}")
        if spec.where == "display" and meter != "sim":
            raise CalibError(
                "--lut3d-in display: only the built-in simulated display (--meter sim) has a "
                "LUT box to load; use --lut3d-in software"
            )
        lut = read_verified_lut(spec.path)
        mapping = _mapping(spec, profile)
        return cls(spec, lut, mapping, lut3d_expected(mapping, chart_RGB))

    @property
    def against(self) -> str:
        """Get what the patches are compared with, in words."""
        return f"{self.mapping.space.name} through the 3-D LUT"

    @property
    def gamut_reference(self) -> str:
        """Get the reference space the gamut section shows (sRGB for a profile source)."""
        return "profile" if self.mapping.space.is_profile else self.mapping.space.name

    def attach(self, devices: Devices, cleanup: contextlib.ExitStack) -> None:
        """Put the LUT between the patches and the display (the generator or the box)."""
        where = self.spec.where
        if where == "display":
            display = _simulated_display(devices.generator)
            if display is None:
                raise CalibError("--lut3d-in display: the generator drives no simulated display")
            display.load_lut3d(self.lut)
            cleanup.callback(display.load_lut3d, None)
            how = f"in the simulated display's LUT box ({display.lut_box.bits}-bit)"
        else:
            from drivers.generators.lut3d import SoftwareLUT3D

            devices.generator = SoftwareLUT3D(devices.generator, self.lut)
            how = f"in software, tetrahedral, {devices.generator.link_bits}-bit link"
        tone = self.mapping.tone_label
        self.notes.extend(
            [
                f"3-D LUT        {self.spec.path} ({self.lut.size}³), applied {how}",
                f"Source         {self.mapping.space.name}, tone {tone}, white "
                f"{self.spec.white}, intent {self.spec.intent}, {self.spec.input_range} range",
            ]
        )
        if np.any(self.expected.out_of_gamut):
            self.notes.append(
                f"Out of gamut   {int(np.sum(self.expected.out_of_gamut))} source colours "
                "the display cannot show (the LUT maps them; flagged per patch)"
            )
