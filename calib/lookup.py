"""Ask a display profile what a colour becomes, as ArgyllCMS ``xicclu`` does.

Forward, device RGB → the colour the display shows: relative (the ICC PCS, D50, the
display white at Y = 100, as ``xicclu -ff -ir -pX`` prints it ×100) and absolute (the
display's own XYZ in cd/m²: the PCS colour taken back through the profile's ``chad``, or
from D50 to its ``wtpt`` where a v2 profile has no ``chad``, as ``xicclu -ia`` does, and
scaled by its ``lumi``).

Inverse, a colour → the device RGB that shows it (``xicclu -fb``): PCS XYZ (Y = 100),
xyY or CIELAB D50; with ``absolute`` the XYZ or xyY is the display's own, in cd/m². A
colour the display cannot show (the RGB found shows it more than
:data:`IN_GAMUT_DE2000` off) is flagged; the RGB is then the clipped one, and its colour
(the nearest the display shows) is given with its ΔE2000 from the colour asked for.
Where the profile gives the same colour (to float noise) for several codes of a channel
around the RGB found (a flat stretch of a 16-bit table or of a curve), the inverse is not
unique: the codes that show that colour are given (:meth:`ProfileLookup.same_colour_codes`).

The transforms are :class:`calib.verification.expected.ProfileColour`'s (matrix/TRC exact,
LUT profiles inverted numerically).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from calib.colorimetry import D50_XYZ, XYZ_to_Lab_fast, delta_E2000
from calib.errors import CalibError
from calib.verification.expected import ProfileColour
from profiles.icc.profile import ICCProfile

__all__ = [
    "INPUT_KINDS",
    "OUTPUT_SPACES",
    "ProfileLookup",
    "colour_in",
    "Request",
    "parse_requests",
    "parse_triple",
    "request_to_PCS",
]

#: What a value can be given as: device RGB, or a colour (PCS XYZ / xyY, CIELAB D50).
INPUT_KINDS = ("rgb", "xyz", "xyY", "lab")
#: What a colour can be printed as.
OUTPUT_SPACES = ("XYZ", "xyY", "Lab", "LCh")
#: A colour is in gamut when the RGB found shows it this close (ΔE2000): the numerical
#: inverse of a LUT profile finds in-gamut colours to 0.015 and closer, and ArgyllCMS's
#: ``xicclu -fif`` clips colours 0.08 ΔE2000 outside.
IN_GAMUT_DE2000 = 0.05
#: The PCS white as an array.
_D50 = np.asarray(D50_XYZ, dtype=np.float64)
#: The 16-bit codes of a channel on [0, 1].
CODES_16 = 65535
#: XYZ (white Y = 1) this close is the same colour, float noise: where a profile's table
#: rises, a code changes the colour by 1e-9 or more (a code of output over 512 entries).
_SAME_XYZ = 1e-12
#: Channel names, in order.
CHANNELS = ("R", "G", "B")
#: Device classes a display's lookup accepts: displays, and colour-space profiles (sRGB).
DISPLAY_CLASSES = ("mntr", "spac")


def parse_triple(text: str, where: str) -> NDArray[np.float64]:
    """Return three finite numbers from ``"a,b,c"`` (or spaces, tabs), or raise.

    >>> parse_triple("255, 128 0", "--rgb").tolist()
    [255.0, 128.0, 0.0]
    """
    items = [item for item in text.replace(",", " ").split() if item]
    if len(items) != 3:
        raise CalibError(f"{where}: {text.strip()!r} is not three numbers (like 255,128,0)")
    try:
        values = np.array([float(item) for item in items])
    except ValueError:
        raise CalibError(f"{where}: {text.strip()!r} is not three numbers") from None
    if not np.all(np.isfinite(values)):
        raise CalibError(f"{where}: {text.strip()!r} has a value that is not finite")
    return values


def check_values(kind: str, values: NDArray[np.float64], scale: float, where: str) -> None:
    """Raise :class:`CalibError` when ``values`` of ``kind`` cannot be a colour."""
    shown = ",".join(f"{v:g}" for v in values)
    if kind == "rgb" and (np.any(values < 0) or np.any(values > scale)):
        raise CalibError(f"{where}: RGB {shown} outside 0 to {scale:g} (--scale {scale:g})")
    if kind == "xyY" and not (0 < values[0] < 1 and 0 < values[1] < 1 and values[2] >= 0):
        raise CalibError(f"{where}: xyY {shown}: x and y must lie in (0, 1) and Y ≥ 0")
    if kind == "lab" and values[0] < 0:
        raise CalibError(f"{where}: L*a*b* {shown} has L* below 0")


def _Lab(XYZ_100: NDArray[np.float64]) -> NDArray[np.float64]:
    """CIELAB D50 of PCS XYZ with the white at Y = 100 (colour-science's formula, in numpy)."""
    return np.asarray(XYZ_to_Lab_fast(np.asarray(XYZ_100) / 100.0, _D50), dtype=np.float64)


def colour_in(XYZ_100: ArrayLike) -> dict[str, list[float]]:
    """Return a PCS colour (Y = 100 at white) as XYZ, xyY, Lab and LCh (D50).

    >>> colour_in([96.42, 100.0, 82.49])["Lab"]
    [100.0, 0.0, 0.0]
    """
    XYZ = np.asarray(XYZ_100, dtype=np.float64)
    Lab = _Lab(XYZ)
    xy = _xy(XYZ)
    hue = np.degrees(np.arctan2(Lab[2], Lab[1])) % 360.0
    LCh = np.array([Lab[0], np.hypot(Lab[1], Lab[2]), hue])
    return {
        "XYZ": rounded(XYZ),
        "xyY": rounded([xy[0], xy[1], XYZ[1]]),
        "Lab": rounded(Lab),
        "LCh": rounded(LCh),
    }


def _xy(XYZ: NDArray[np.float64]) -> tuple[float, float]:
    total = float(np.sum(XYZ))
    if total <= 0:
        return float(D50_XYZ[0] / np.sum(D50_XYZ)), float(D50_XYZ[1] / np.sum(D50_XYZ))
    return float(XYZ[0] / total), float(XYZ[1] / total)


def rounded(values: Iterable[float]) -> list[float]:
    """Round away float noise (12 significant digits): JSON stays exact enough to invert."""
    return [float(f"{float(v):.12g}") + 0.0 for v in values]


def _to_absolute(profile: ICCProfile) -> NDArray[np.float64]:
    """Return the matrix from PCS XYZ to the display's own XYZ (white Y ≈ 1).

    The inverse ``chad`` where the profile has one (what ``xicclu -ia`` does); else, in a
    v2 profile, Bradford from D50 to the media white ``wtpt``; else none (a v4 profile's
    ``wtpt`` is D50).
    """
    import colour

    chad = profile.chad
    if chad is not None and abs(np.linalg.det(chad)) > 1e-9:
        return np.asarray(np.linalg.inv(chad), dtype=np.float64)
    white = profile.white_XYZ
    if profile.version[0] < 4 and white is not None and white[1] > 0:
        return np.asarray(
            colour.adaptation.matrix_chromatic_adaptation_VonKries(
                np.asarray(D50_XYZ), white / white[1], transform="Bradford"
            ),
            dtype=np.float64,
        )
    return np.eye(3)


@dataclass(frozen=True)
class Request:
    """One value asked about: its kind (:data:`INPUT_KINDS`), the numbers as given, where."""

    kind: str
    values: NDArray[np.float64]
    where: str


def parse_requests(
    given: dict[str, tuple[str, ...]], stdin_lines: Iterable[str] | None, scale: float
) -> list[Request]:
    """Return the requests of each ``--rgb``/``--xyz``/``--xyY``/``--lab`` text, in order.

    A text ``-`` stands for the lines of ``stdin_lines``, one value a line (empty lines and
    ``#`` comments skipped); so does no value at all, as RGB (as ``xicclu`` reads stdin).
    """
    if not any(given.values()):
        given = {**given, "rgb": ("-",)}
    requests = []
    for kind in INPUT_KINDS:
        for text in given.get(kind, ()):
            if text.strip() != "-":
                requests.append(_request(kind, text, f"--{kind} {text.strip()!r}", scale))
                continue
            for number, line in enumerate(stdin_lines or (), start=1):
                line = line.split("#", 1)[0].strip()
                if line:
                    requests.append(_request(kind, line, f"stdin line {number}", scale))
            stdin_lines = None  # read once
    if not requests:
        raise CalibError(
            "no value to look up: give --rgb, --xyz, --xyY or --lab, or lines on stdin"
        )
    return requests


def _request(kind: str, text: str, where: str, scale: float) -> Request:
    values = parse_triple(text, where)
    check_values(kind, values, scale, where)
    return Request(kind, values, where)


def request_to_PCS(
    kind: str,
    values: NDArray[np.float64],
    to_absolute: NDArray[np.float64] | None,
    lumi: float | None,
) -> NDArray[np.float64]:
    """Return the PCS XYZ (white Y = 100) of a colour request (``xyz``, ``xyY``, ``lab``).

    ``to_absolute`` None: the values are relative (PCS); else they are the display's own
    in cd/m², taken back to the PCS by the inverse of ``to_absolute`` and ``lumi``.
    """
    import colour

    if kind == "lab":
        white = colour.XYZ_to_xy(np.asarray(D50_XYZ))
        return 100.0 * np.asarray(colour.Lab_to_XYZ(values, white), dtype=np.float64)
    XYZ = values if kind == "xyz" else np.asarray(colour.xyY_to_XYZ(values), dtype=np.float64)
    if to_absolute is None or lumi is None:
        return np.asarray(XYZ, dtype=np.float64)
    return np.asarray(100.0 * np.linalg.solve(to_absolute, XYZ / lumi), dtype=np.float64)


class ProfileLookup:
    """A display profile's forward and inverse lookups, with the absolute scale.

    Parameters
    ----------
    profile
        An RGB display (or colour-space) profile, matrix/TRC or with an RGB → XYZ ``A2B0``.
    name
        What to call it in error messages.
    """

    def __init__(self, profile: ICCProfile, name: str) -> None:
        if profile.colour_space != "RGB ":
            raise CalibError(
                f"{name}: not an RGB profile (colour space {profile.colour_space.strip()!r})"
            )
        if profile.device_class not in DISPLAY_CLASSES:
            raise CalibError(
                f"{name}: not a display profile (class {profile.device_class!r}); "
                "calib lookup needs a display (mntr) or colour-space (spac) profile"
            )
        try:
            self.colour = ProfileColour(profile, name)
        except CalibError as exc:
            raise CalibError(str(exc).replace("calib verify", "calib lookup")) from None
        self.name = name
        self.to_absolute = _to_absolute(profile)
        lumi = profile.luminance_cd_m2
        self.luminance_cd_m2 = (
            lumi if lumi is not None and math.isfinite(lumi) and lumi > 0 else None
        )

    def forward(self, RGB: ArrayLike) -> list[dict[str, Any]]:
        """Return what the display shows for RGB (N, 3) on [0, 1]: relative and absolute."""
        RGB = np.asarray(RGB, dtype=np.float64).reshape(-1, 3)
        if len(RGB) == 0:
            return []
        XYZ_100 = 100.0 * self.colour.RGB_to_PCS(RGB)
        return [self._forward_row(rgb, xyz) for rgb, xyz in zip(RGB, XYZ_100, strict=True)]

    def _forward_row(self, RGB: NDArray[np.float64], XYZ_100: NDArray[np.float64]) -> dict:
        row: dict[str, Any] = {"RGB": rounded(RGB), "relative": colour_in(XYZ_100)}
        row["absolute"] = self.absolute(XYZ_100)
        return row

    def absolute(self, XYZ_100: NDArray[np.float64]) -> dict[str, list[float]] | None:
        """Return the display's own XYZ and xyY in cd/m² of a PCS colour, None without lumi."""
        if self.luminance_cd_m2 is None:
            return None
        XYZ = self.to_absolute @ (XYZ_100 / 100.0) * self.luminance_cd_m2
        xy = _xy(XYZ)
        return {"XYZ_cd_m2": rounded(XYZ), "xyY_cd_m2": rounded([xy[0], xy[1], XYZ[1]])}

    def inverse(self, XYZ_100: ArrayLike) -> list[dict[str, Any]]:
        """Return the RGB that shows each PCS XYZ (N, 3; Y = 100 at white), flagged.

        Each row: ``RGB`` (on [0, 1], clipped), ``in_gamut``, ``shown`` (the colour that
        RGB gives, relative and absolute), ``delta_E2000`` between it and the request, and
        ``same_colour_codes`` (:meth:`same_colour_codes`: None where the RGB is the only
        one to a 16-bit code that shows that colour).
        """
        XYZ_100 = np.asarray(XYZ_100, dtype=np.float64).reshape(-1, 3)
        if len(XYZ_100) == 0:
            return []
        RGB, outside = self.colour.PCS_to_RGB(XYZ_100 / 100.0)
        RGB = np.clip(RGB, 0.0, 1.0)
        shown = 100.0 * self.colour.RGB_to_PCS(RGB)
        dE = np.atleast_1d(delta_E2000(_Lab(XYZ_100), _Lab(shown)))
        outside = outside | (dE > IN_GAMUT_DE2000)
        same = self.same_colour_codes(RGB)
        return [
            {
                "RGB": rounded(RGB[i]),
                "in_gamut": not bool(outside[i]),
                "requested": colour_in(XYZ_100[i]),
                "shown": {"relative": colour_in(shown[i]), "absolute": self.absolute(shown[i])},
                "delta_E2000": rounded([dE[i]])[0],
                "same_colour_codes": same[i],
            }
            for i in range(len(XYZ_100))
        ]

    def same_colour_codes(self, RGB: ArrayLike) -> list[dict[str, list[int]] | None]:
        """Return, per RGB (N, 3) on [0, 1], the codes around it that show its very colour.

        For each channel whose value can move by a 16-bit code (1/65535) either way with
        the profile giving the same XYZ (to float noise, :data:`_SAME_XYZ`: a run of
        equal entries in a 16-bit table), the lowest and highest 16-bit codes of that run,
        the other channels held: ``{"R": [0, 47]}``. None where every channel's
        neighbouring codes show other colours, so the RGB is the only one (to a code)
        that shows it.
        """
        RGB = np.clip(np.asarray(RGB, dtype=np.float64).reshape(-1, 3), 0.0, 1.0)
        XYZ = self.colour.RGB_to_PCS(RGB)
        rows: list[dict[str, list[int]] | None] = [None] * len(RGB)
        for channel, name in enumerate(CHANNELS):
            down = self._same_colour_extent(RGB, XYZ, channel, -1.0)
            up = self._same_colour_extent(RGB, XYZ, channel, 1.0)
            code = RGB[:, channel] * CODES_16
            for i in np.flatnonzero((down > 0) | (up > 0)):
                entry: dict[str, list[int]] = rows[i] or {}
                entry[name] = [round(code[i] - down[i]), round(code[i] + up[i])]
                rows[i] = entry
        return rows

    def _same_colour_extent(
        self, RGB: NDArray[np.float64], XYZ: NDArray[np.float64], channel: int, sign: float
    ) -> NDArray[np.float64]:
        """Return how many whole codes each RGB's channel moves (``sign``) with XYZ the same.

        One forward pass for all; where a code's move leaves the colour, moves of 2, 4,
        8 … codes, then bisection between the last move that keeps it and the first
        that does not (a flat stretch of a monotone table is one run).
        """
        room = np.floor((RGB[:, channel] if sign < 0 else 1.0 - RGB[:, channel]) * CODES_16)
        extent = np.zeros(len(RGB))  # codes known to keep the colour
        beyond = np.full(len(RGB), np.inf)  # codes known to change it

        def keeps(rows: NDArray[np.intp], codes: NDArray[np.float64]) -> NDArray[np.bool_]:
            moved = RGB[rows].copy()
            moved[:, channel] += sign * codes / CODES_16
            change = np.abs(self.colour.RGB_to_PCS(moved) - XYZ[rows])
            return np.all(change <= _SAME_XYZ, axis=1)

        rows = np.flatnonzero(room >= 1)
        step = 1.0
        while rows.size:
            codes = np.minimum(step, room[rows])
            same = keeps(rows, codes)
            extent[rows[same]] = codes[same]
            beyond[rows[~same]] = codes[~same]
            rows = rows[same & (codes < room[rows])]
            step *= 2.0
        rows = np.flatnonzero(np.isfinite(beyond) & (beyond - extent > 1))
        while rows.size:
            middle = np.floor(0.5 * (extent[rows] + beyond[rows]))
            same = keeps(rows, middle)
            extent[rows[same]] = middle[same]
            beyond[rows[~same]] = middle[~same]
            rows = rows[beyond[rows] - extent[rows] > 1]
        return extent


def read_lookup(path: str) -> ProfileLookup:
    """Read the profile at ``path`` with our ICC reader; return its lookup."""
    from profiles.icc import read_profile

    try:
        profile = read_profile(path)
    except OSError as exc:
        raise CalibError(f"{path}: cannot read ({exc.strerror or exc})") from None
    return ProfileLookup(profile, str(path))
