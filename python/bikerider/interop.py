"""Names and imports shared by every export to python-control and SciPy.

python-control refers to systems and signals by name in ``interconnect``
(``"whipple_v4p5.roll"``), and parses those references, so every exported name
must be a Python identifier: :func:`identifier` makes one from any text and
:func:`system_name` builds the name of an exported system from the model, the
speed and (optionally) the input-output pair, e.g. ``whipple_v4p5`` or
``whipple_steer_torque_to_heading_v4``.
"""

from __future__ import annotations

import math
import re
from typing import Any

from .cli.tools import require

__all__ = ["control_module", "identifier", "signal_module", "speed_tag", "system_name"]

#: Anything but ASCII letters, digits and the underscore (python-control's
#: signal references are plain ASCII names).
_NOT_IDENTIFIER = re.compile(r"[^0-9A-Za-z_]")


def identifier(text: str) -> str:
    """``text`` as a Python identifier: every character that cannot appear in
    one becomes ``_``, and a leading digit gets a ``_`` in front."""
    name = _NOT_IDENTIFIER.sub("_", text)
    if not name:
        return "_"
    return f"_{name}" if name[0].isdigit() else name


def speed_tag(speed: float) -> str:
    """A speed [m/s] as identifier-safe text: 4.5 → ``v4p5``, -1 → ``vm1``,
    1e-5 → ``v1em05``."""
    value = float(speed)
    if not math.isfinite(value):
        raise ValueError(f"speed = {value!r} must be finite")
    text = f"{value:g}".replace("-", "m").replace("+", "").replace(".", "p")
    return f"v{text}"


def system_name(
    model: str, speed: float, input: str | None = None, output: str | None = None
) -> str:
    """Identifier-safe name of an exported system: ``{model}_v{speed}``, or
    ``{model}_{input}_to_{output}_v{speed}`` for one input-output pair."""
    parts = [model]
    if input is not None and output is not None:
        parts += [input, "to", output]
    parts.append(speed_tag(speed))
    return identifier("_".join(parts))


def control_module(needed_by: str = "to_control") -> Any:
    """python-control, or ImportError naming the ``interop`` extra."""
    return require("control", needed_by)


def signal_module(needed_by: str = "to_scipy") -> Any:
    """``scipy.signal``, or ImportError naming the ``interop`` extra."""
    return require("scipy.signal", needed_by)
