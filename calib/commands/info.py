"""``calib info PROFILE.icc [--json]``: the header and every tag of an ICC profile."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import click

__all__ = ["command", "describe_profile", "format_profile_report"]

_CLASS_NAMES = {
    "scnr": "input",
    "mntr": "display",
    "prtr": "output",
    "link": "device link",
    "spac": "colour space",
    "abst": "abstract",
    "nmcl": "named colour",
}
_INTENT_NAMES = {
    0: "perceptual",
    1: "media-relative colorimetric",
    2: "saturation",
    3: "ICC-absolute colorimetric",
}
_TRC_TAGS = {"R": "rTRC", "G": "gTRC", "B": "bTRC"}
_COLORANT_TAGS = {"R": "rXYZ", "G": "gXYZ", "B": "bXYZ"}


@click.command("info")
@click.argument("profile_path", metavar="PROFILE.icc", type=click.Path(path_type=Path))
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object instead of text.")
def command(profile_path: Path, as_json: bool) -> None:
    """Print the header and every tag of PROFILE.icc in human terms.

    White point and colorants are given as XYZ (relative, Y = 1) and xy, both
    as stored (adapted to D50) and, where the profile has a chad tag, as
    measured (through the inverse of chad).
    """
    from profiles.icc.profile import read_profile

    profile = read_profile(profile_path)
    info = describe_profile(profile, path=str(profile_path))
    if as_json:
        click.echo(json.dumps(_json_safe(info), indent=2, ensure_ascii=False, allow_nan=False))
    else:
        click.echo(format_profile_report(info))


# -- the description (a JSON-able dict) ---------------------------------------


def _json_safe(value: Any) -> Any:
    """Replace non-finite floats (NaN effective gammas) by None, recursively."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _json_safe(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(item) for item in value]
    return value


def _signature(value: str) -> str | None:
    """Show a signature without trailing blanks; None for zero; hex if unprintable."""
    if value == "\0\0\0\0":
        return None
    if all(32 <= ord(ch) < 127 for ch in value):
        return value.rstrip(" ")
    return "0x" + value.encode("latin-1").hex()


def _xy(XYZ: Any) -> list[float] | None:
    total = float(sum(XYZ))
    if total == 0.0:
        return None
    return [float(XYZ[0]) / total, float(XYZ[1]) / total]


def _numbers(values: Any) -> list[float]:
    return [float(v) for v in values]


def _gamma_text(gamma: float) -> str:
    """Say the effective gamma, or why there is none (a curve at 0 or 1 at mid-grey)."""
    import math

    if math.isfinite(gamma):
        return f"effective gamma ≈ {gamma:.2f}"
    return "no effective gamma (the curve is 0 or 1 at 50 % input: constant or degenerate)"


def _curve_summary(curve: object) -> dict[str, Any]:
    from profiles.icc.curves import ParametricCurve, TabulatedCurve, effective_gamma

    if isinstance(curve, ParametricCurve):
        summary: dict[str, Any] = {
            "type": "para",
            "function_type": curve.function_type,
            "params": list(curve.params),
            "effective_gamma": effective_gamma(curve),
        }
        if curve.function_type == 0:
            summary["text"] = f"gamma {curve.gamma:.4g} (para type 0)"
        else:
            names = "gabcdef"
            params = ", ".join(f"{n}={p:.5g}" for n, p in zip(names, curve.params))
            summary["text"] = (
                f"para type {curve.function_type} ({params}), "
                f"{_gamma_text(summary['effective_gamma'])}"
            )
        return summary
    if isinstance(curve, TabulatedCurve):
        if curve.gamma is not None:
            return {
                "type": "curv",
                "entries": 1,
                "gamma": curve.gamma,
                "text": f"gamma {curve.gamma:.4g} (curv, 1 entry)",
            }
        if curve.is_identity:
            return {"type": "curv", "entries": 0, "text": "identity (curv, 0 entries)"}
        gamma = effective_gamma(curve)
        return {
            "type": "curv",
            "entries": len(curve.values),
            "effective_gamma": gamma,
            "text": f"tabulated, {len(curve.values)} entries, {_gamma_text(gamma)}",
        }
    return {"type": None, "text": "not a curve this reader decodes (kept raw)"}


def _vcgt_summary(vcgt: Any) -> dict[str, Any]:
    """Say what a ``vcgt`` holds: entries, each channel's range, identity, monotone."""
    from profiles.icc.vcgt import first_decrease

    low, high = vcgt.curves.min(axis=0), vcgt.curves.max(axis=0)
    ranges = ", ".join(f"{c} {lo:.4f}-{hi:.4f}" for c, lo, hi in zip("RGB", low, high))
    form = "formula, sampled to" if vcgt.formula is not None else "table,"
    text = f"{form} {vcgt.entries} entries ({8 * vcgt.entry_size}-bit): {ranges}"
    if vcgt.is_identity:
        text += ", identity (loading it changes nothing)"
    falls = first_decrease(vcgt.curves)
    if falls is not None:
        text += f", NOT monotone ({'RGB'[falls[1]]} falls at entry {falls[0]})"
    return {
        "entries": vcgt.entries,
        "entry_bits": 8 * vcgt.entry_size,
        "formula": None if vcgt.formula is None else [list(f) for f in vcgt.formula],
        "min": _numbers(low),
        "max": _numbers(high),
        "identity": vcgt.is_identity,
        "monotone": falls is None,
        "text": text,
    }


def _tag_summary(value: object) -> tuple[str, Any]:
    """Return (one-line text, JSON value) for a decoded tag value."""
    import numpy as np

    from profiles.icc.curves import ParametricCurve, TabulatedCurve
    from profiles.icc.vcgt import VideoCardGamma

    if isinstance(value, VideoCardGamma):
        summary = _vcgt_summary(value)
        return summary["text"], summary
    if isinstance(value, str):
        text = value if len(value) <= 70 else value[:67] + "..."
        return json.dumps(text, ensure_ascii=False), value
    if isinstance(value, ParametricCurve | TabulatedCurve):
        summary = _curve_summary(value)
        return summary["text"], summary
    if isinstance(value, np.ndarray):
        if value.shape == (3,):
            xy = _xy(value)
            text = "XYZ " + " ".join(f"{v:.4f}" for v in value)
            if xy is not None:
                text += f"  xy {xy[0]:.4f} {xy[1]:.4f}"
            return text, _numbers(value)
        flat = value.reshape(-1)
        shown = " ".join(f"{v:.4f}" for v in flat[:9])
        more = " ..." if flat.size > 9 else ""
        return f"{flat.size} numbers: {shown}{more}", value.tolist()
    return "kept raw (not decoded)", None


def describe_profile(profile: Any, *, path: str | None = None) -> dict[str, Any]:
    """Return everything ``calib info`` reports about a profile, as a JSON-able dict.

    Parameters
    ----------
    profile
        A :class:`profiles.icc.profile.ICCProfile`, as read from a file.
    path
        The file it was read from, for the report.
    """
    info: dict[str, Any] = {
        "file": path,
        "description": profile.description,
        "copyright": profile.copyright,
        "header": _header(profile),
        "profile_id": _profile_id(profile),
    }
    tags = _tags(profile)
    info["tags"] = tags
    chad_inverse = _chad_inverse(profile.chad)
    info["chad"] = None if profile.chad is None else profile.chad.tolist()
    info.update(_whites(profile, chad_inverse))
    info["luminance_cd_m2"] = profile.luminance_cd_m2
    info["colorants"] = _colorants(profile, chad_inverse)
    info["trc"] = _trcs(profile)
    vcgt = profile.tags.get("vcgt")
    info["vcgt"] = None if isinstance(vcgt, bytes | None) else _vcgt_summary(vcgt)
    info["is_matrix_trc"] = profile.is_matrix_trc
    info["unknown_tags"] = [
        {"signature": row["signature"], "type": row["type"], "size": row["size"]}
        for row in tags
        if not row["decoded"]
    ]
    info["problems"] = profile.validate()
    return info


def _header(profile: Any) -> dict[str, Any]:
    major, minor, bugfix = profile.version
    intent = profile.rendering_intent
    return {
        "version": f"{major}.{minor}.{bugfix}",
        "device_class": _signature(profile.device_class),
        "device_class_name": _CLASS_NAMES.get(profile.device_class, "unknown"),
        "colour_space": _signature(profile.colour_space),
        "pcs": _signature(profile.pcs),
        "rendering_intent": intent,
        "rendering_intent_name": _INTENT_NAMES.get(intent, "unknown"),
        "created": None if profile.created is None else profile.created.isoformat(),
        "creator": _signature(profile.creator),
        "cmm": _signature(profile.cmm),
        "platform": _signature(profile.platform),
        "manufacturer": _signature(profile.manufacturer),
        "model": _signature(profile.model),
        "flags": profile.flags,
        "attributes": profile.attributes,
        "illuminant_XYZ": _numbers(profile.illuminant_XYZ),
    }


def _profile_id(profile: Any) -> dict[str, Any]:
    if profile.version[0] < 4:
        status = "none (v2 profiles have no profile ID)"
    elif not any(profile.profile_id):
        status = "not set"
    else:
        status = "verifies" if profile.profile_id_valid else "does NOT verify"
    return {
        "hex": profile.profile_id.hex() if any(profile.profile_id) else None,
        "status": status,
        "verifies": profile.profile_id_valid,
    }


def _tags(profile: Any) -> list[dict[str, Any]]:
    first_at: dict[int, str] = {}
    tags = []
    for entry in profile.tag_table:
        value = profile.tags.get(entry.signature)
        text, json_value = _tag_summary(value)
        row: dict[str, Any] = {
            "signature": entry.signature,
            "type": entry.type_signature,
            "offset": entry.offset,
            "size": entry.size,
            "decoded": not isinstance(value, bytes),
            "text": text,
            "value": json_value,
        }
        if entry.offset in first_at:
            row["shares_data_with"] = first_at[entry.offset]
        else:
            first_at[entry.offset] = entry.signature
        tags.append(row)
    return tags


def _chad_inverse(chad: Any) -> Any:
    import numpy as np

    if chad is None:
        return None
    with np.errstate(all="ignore"):
        try:
            return np.linalg.inv(chad)
        except np.linalg.LinAlgError:
            return None


def _whites(profile: Any, chad_inverse: Any) -> dict[str, Any]:
    white = profile.white_XYZ
    out: dict[str, Any] = {"white": None, "adopted_white": None}
    if white is not None:
        out["white"] = {"XYZ": _numbers(white), "xy": _xy(white)}
    if chad_inverse is not None and white is not None:
        # v4: wtpt is D50 and chad⁻¹ gives the display white; v2 (ours): wtpt is that
        # white already, and chad⁻¹ · D50 gives it again.
        from profiles.icc.profile import PCS_ILLUMINANT_XYZ

        adopted = chad_inverse @ PCS_ILLUMINANT_XYZ
        out["adopted_white"] = {"XYZ": _numbers(adopted), "xy": _xy(adopted)}
    return out


def _colorants(profile: Any, chad_inverse: Any) -> dict[str, Any] | None:
    import numpy as np

    colorants: dict[str, Any] = {}
    for channel, signature in _COLORANT_TAGS.items():
        XYZ = profile.tags.get(signature)
        if not (isinstance(XYZ, np.ndarray) and XYZ.shape == (3,)):
            continue
        item: dict[str, Any] = {"XYZ_D50": _numbers(XYZ), "xy_D50": _xy(XYZ)}
        if chad_inverse is not None:
            measured = chad_inverse @ XYZ
            item["XYZ"] = _numbers(measured)
            item["xy"] = _xy(measured)
        colorants[channel] = item
    return colorants or None


def _trcs(profile: Any) -> dict[str, Any] | None:
    from profiles.icc.curves import ParametricCurve, TabulatedCurve

    trc: dict[str, Any] = {}
    for channel, signature in _TRC_TAGS.items():
        curve = profile.tags.get(signature)
        if isinstance(curve, ParametricCurve | TabulatedCurve):
            trc[channel] = _curve_summary(curve)
        elif signature in profile.tags:
            trc[channel] = _curve_summary(None)
    return trc or None


# -- text ---------------------------------------------------------------------


def _fmt_XYZ(item: dict[str, Any] | None, XYZ_key: str = "XYZ", xy_key: str = "xy") -> str:
    if item is None:
        return "-"
    text = "XYZ " + " ".join(f"{v:.4f}" for v in item[XYZ_key])
    if item.get(xy_key) is not None:
        x, y = item[xy_key]
        text += f"   xy {x:.4f} {y:.4f}"
    return text


def format_profile_report(info: dict[str, Any]) -> str:
    """Format :func:`describe_profile`'s dict as the text ``calib info`` prints."""
    header = info["header"]
    lines = []

    def row(label: str, value: object) -> None:
        lines.append(f"{label:<24}{value}")

    if info.get("file"):
        row("File", info["file"])
    row("Description", info["description"] if info["description"] is not None else "-")
    row("Copyright", info["copyright"] if info["copyright"] is not None else "-")
    row("Version", header["version"])
    row("Class", f"{header['device_class']} ({header['device_class_name']})")
    row("Colour space", header["colour_space"])
    row("PCS", header["pcs"])
    row("Rendering intent", f"{header['rendering_intent_name']} ({header['rendering_intent']})")
    row("Created", header["created"] or "-")
    row("Creator", header["creator"] or "-")
    if header["cmm"]:
        row("Preferred CMM", header["cmm"])
    if header["manufacturer"] or header["model"]:
        row("Device", f"{header['manufacturer'] or '-'} / {header['model'] or '-'}")
    profile_id = info["profile_id"]
    row("Profile ID", f"{profile_id['hex'] or '-'} ({profile_id['status']})")
    lines.append("")

    if info["white"] is not None:
        row("White point (wtpt)", _fmt_XYZ(info["white"]))
    if info["adopted_white"] is not None:
        row("Display white (chad⁻¹)", _fmt_XYZ(info["adopted_white"]))
    if info["luminance_cd_m2"] is not None:
        row("Luminance", f"{info['luminance_cd_m2']:.2f} cd/m²")
    if info["colorants"]:
        for channel, item in info["colorants"].items():
            row(f"{channel} colorant (D50)", _fmt_XYZ(item, "XYZ_D50", "xy_D50"))
        for channel, item in info["colorants"].items():
            if "XYZ" in item:
                row(f"{channel} colorant (chad⁻¹)", _fmt_XYZ(item))
    if info["trc"]:
        for channel, item in info["trc"].items():
            row(f"{channel} TRC", item["text"])
    if info.get("vcgt") is not None:
        row("Calibration (vcgt)", info["vcgt"]["text"])
    lines.append("")

    lines.append(f"Tags ({len(info['tags'])})")
    for tag in info["tags"]:
        shared = (
            f" (shares data with {tag['shares_data_with']!r})" if "shares_data_with" in tag else ""
        )
        signature, kind = repr(tag["signature"]), repr(tag["type"])
        lines.append(f"  {signature:<7}{kind:<7}{tag['size']:>8} bytes  {tag['text']}{shared}")
    if info["problems"]:
        lines.append("")
        lines.append("Problems")
        lines.extend(f"  {problem}" for problem in info["problems"])
    return "\n".join(lines)
