"""``calib install PROFILE.icc``: make a profile the screen's display profile.

Copies it to the user's ICC folder (``$XDG_DATA_HOME/icc``, by default
``~/.local/share/icc``), sets the ``_ICC_PROFILE`` property of the X screen (what colour
managed X applications read) and registers it with colord through ``colormgr
import-profile`` when ``colormgr`` is installed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import click

__all__ = ["command", "copy_to_icc_folder", "icc_folder", "register_with_colord"]

#: How long ``colormgr import-profile`` may take, s.
COLORMGR_TIMEOUT_S = 30.0


@click.command("install")
@click.argument("profile_path", metavar="PROFILE.icc", type=click.Path(path_type=Path))
@click.option("--screen", default=None, help="X display and screen, e.g. :0 (default: $DISPLAY).")
@click.option("--no-colord", is_flag=True, help="Do not register the profile with colord.")
def command(profile_path: Path, screen: str | None, no_colord: bool) -> None:
    """Install PROFILE.icc as the display profile of the X screen.

    It is copied to $XDG_DATA_HOME/icc, set as the _ICC_PROFILE property of the
    screen's root window, and imported into colord (colormgr) when that is present.
    The calibration curves are not loaded: `calib load PROFILE.icc` does that.
    """
    from calib.errors import CalibError
    from drivers.screen import NotSupportedHere
    from drivers.screen.icc import set_icc_profile
    from profiles.icc.profile import read_profile

    if sys.platform == "darwin" or sys.platform in ("win32", "cygwin"):
        raise CalibError(f"installing profiles is not supported on {sys.platform} yet")
    if not profile_path.is_file():
        raise CalibError(f"{profile_path}: no such file")
    profile = read_profile(profile_path)  # refuses what is not a profile, in one line
    if profile.device_class != "mntr":
        raise CalibError(f"{profile_path}: not a display profile (class {profile.device_class!r})")
    data = profile_path.read_bytes()
    installed = copy_to_icc_folder(profile_path, data)
    click.echo(f"copied to {installed}")
    try:
        name = set_icc_profile(data, display_name=screen)
    except NotSupportedHere as exc:
        click.echo(f"notice: {exc}; the X property is not set", err=True)
    else:
        click.echo(f"set {name} on the root window of {screen or os.environ.get('DISPLAY')}")
    if not no_colord:
        click.echo(register_with_colord(installed))
    if profile.vcgt is not None:
        click.echo(f"its calibration curves are not loaded: calib load {profile_path}")


def icc_folder() -> Path:
    """Return the user's ICC folder: ``$XDG_DATA_HOME/icc`` or ``~/.local/share/icc``."""
    base = os.environ.get("XDG_DATA_HOME") or ""
    root = Path(base) if os.path.isabs(base) else Path.home() / ".local" / "share"
    return root / "icc"


def copy_to_icc_folder(profile_path: Path, data: bytes) -> Path:
    """Write ``data`` to the ICC folder under the profile's file name, atomically."""
    folder = icc_folder()
    folder.mkdir(parents=True, exist_ok=True)
    target = folder / profile_path.name
    descriptor, temporary = tempfile.mkstemp(dir=folder, prefix=".", suffix=".icc")
    try:
        with os.fdopen(descriptor, "wb") as stream:
            stream.write(data)
        os.chmod(temporary, 0o644)
        os.replace(temporary, target)
    except BaseException:
        Path(temporary).unlink(missing_ok=True)
        raise
    return target


def register_with_colord(installed: Path) -> str:
    """Run ``colormgr import-profile``; return a line saying what happened."""
    colormgr = shutil.which("colormgr")
    if colormgr is None:
        return "notice: colormgr is not installed: the profile is not registered with colord"
    try:
        done = subprocess.run(
            [colormgr, "import-profile", str(installed)],
            capture_output=True,
            text=True,
            timeout=COLORMGR_TIMEOUT_S,
            stdin=subprocess.DEVNULL,
            check=False,
        )
    except (OSError, subprocess.TimeoutExpired) as exc:
        return f"notice: colormgr import-profile failed ({exc}): not registered with colord"
    if done.returncode != 0 and "exist" in (done.stderr + done.stdout).lower():
        # colord watches the ICC folder: the copy there is registered already.
        return "registered with colord (it already had the profile in its ICC folder)"
    if done.returncode != 0:
        why = " ".join((done.stderr or done.stdout).split()) or f"exit {done.returncode}"
        return f"notice: colormgr import-profile: {why}"
    return "registered with colord (colormgr import-profile)"
