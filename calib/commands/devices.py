"""``calib devices``: list serial ports and, with ``--probe``, the instrument on each."""

from __future__ import annotations

import json
from typing import Any

import click

__all__ = ["command", "list_serial_ports", "probe_port"]


def list_serial_ports() -> list[dict[str, Any]]:
    """Return the serial ports pyserial finds: device, description, hardware id."""
    from serial.tools import list_ports

    return [
        {"device": p.device, "description": p.description, "hwid": p.hwid}
        for p in sorted(list_ports.comports(), key=lambda p: p.device)
    ]


def probe_port(port: str, timeout_s: float = 0.5) -> str | None:
    """Return the identity of the first known instrument answering on ``port``, or None.

    Each driver's probe sends only its identity query (K-10 ``P0``, CR ``RC Model``,
    specbos ``*idn?``) and closes the port again.
    """
    from drivers.registry import COLORIMETERS, colorimeter_class

    for name in COLORIMETERS:
        driver: Any = colorimeter_class(name)
        identity = driver.probe(port, timeout_s=timeout_s)
        if identity is not None:
            return identity
    return None


@click.command("devices")
@click.option("--probe", is_flag=True, help="Ask each port which known instrument is on it.")
@click.option(
    "--port",
    "ports",
    multiple=True,
    metavar="PORT",
    help="Also list (and probe) this port or URL, e.g. a pty from `calib sim serve`.",
)
@click.option(
    "--timeout",
    "timeout_s",
    type=click.FloatRange(min=0.0, min_open=True),
    default=0.5,
    show_default=True,
    help="Probe reply timeout per instrument kind, s.",
)
@click.option("--json", "as_json", is_flag=True, help="One JSON object per port, per line.")
def command(probe: bool, ports: tuple[str, ...], timeout_s: float, as_json: bool) -> None:
    """List serial ports; with --probe, name the known instrument answering on each."""
    found = list_serial_ports()
    known = {entry["device"] for entry in found}
    for port in ports:
        if port not in known:
            found.append({"device": port, "description": "given with --port", "hwid": ""})
    if not found:
        click.echo("no serial ports found (is the instrument plugged in?)", err=True)
        return
    for entry in found:
        if probe:
            entry["instrument"] = probe_port(entry["device"], timeout_s)
        if as_json:
            click.echo(json.dumps(entry))
            continue
        line = f"{entry['device']}  {entry['description']}"
        if entry["hwid"] and entry["hwid"] != "n/a":
            line += f"  [{entry['hwid']}]"
        if probe:
            line += f"  -> {entry['instrument'] or 'no known instrument'}"
        click.echo(line)
