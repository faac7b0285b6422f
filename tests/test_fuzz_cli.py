"""Fuzzing the command line: any option values, ordinary or hostile, end with
exit status 0 and strict JSON, or exit status 2 and one line on stderr naming
what is wrong; never a traceback or another status. Run in-process through
:func:`bikerider.cli.main` (fast); ``tests/test_cli.py`` runs the installed console
script. The example budget is fixed; ``BIKERIDER_FUZZ_SCALE=10`` multiplies it."""

from __future__ import annotations

import contextlib
import io
import json
import os

from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from bikerider.cli import main

SCALE = float(os.environ.get("BIKERIDER_FUZZ_SCALE", "1"))

NUMBER = st.one_of(
    st.sampled_from(
        ["0", "-1", "1e-300", "1e300", "nan", "inf", "-inf", "1e-3", "4", "7.5", "20", "x", "", "٣"]
    ),
    st.floats(-50, 50).map(repr),
)
SPEEDS = st.one_of(
    st.builds(
        lambda a, b, n: f"{a}:{b}:{n}", NUMBER, NUMBER, st.sampled_from(["1", "3", "0", "-2"])
    ),
    st.sampled_from(["0:10:11", "1:2", "a:b:c", "4:4:1", "0:10:1000000"]),
)


def _command(draw: st.DrawFn) -> list[str]:
    kind = draw(st.sampled_from(["eig", "speeds", "tf", "controllability", "simulate"]))
    model = ["--model", draw(st.sampled_from(["whipple", "extended", "detailed", "bogus"]))]
    if kind == "eig":
        return ["eig", *model, "--speeds", draw(SPEEDS)]
    if kind == "speeds":
        return ["speeds", *model]
    if kind == "tf":
        return [
            "tf",
            *model,
            "--input",
            draw(st.sampled_from(["steer_torque", "lean_torque", "roll_torque", "x"])),
            "--output",
            draw(
                st.sampled_from(["roll", "steer", "heading", "lateral_position", "yaw_rate", "q"])
            ),
            "--speed",
            draw(NUMBER),
        ]
    if kind == "controllability":
        return ["controllability", *model, "--speeds", draw(SPEEDS), "--horizon", draw(NUMBER)]
    manoeuvre = draw(
        st.sampled_from(
            [
                "curve-entry",
                "impulse",
                "lane-change",
                "s-bend",
                "single-lane-change",
                "double-lane-change",
            ]
        )
    )
    args = ["simulate", manoeuvre, "--plant", model[1], "--speed", draw(NUMBER)]
    for option in ("--delay", "--dt", "--sensory-noise", "--motor-noise", "--seed"):
        if draw(st.booleans()):
            args += [option, draw(NUMBER)]
    if manoeuvre == "impulse":
        args += ["--duration", "2"]
    return args


@st.composite
def commands(draw: st.DrawFn) -> list[str]:
    return [*_command(draw), "--json"]


@settings(
    max_examples=int(80 * SCALE),
    deadline=30_000,
    suppress_health_check=[HealthCheck.too_slow],
    derandomize=True,
)
@given(argv=commands())
def test_any_command_line_exits_cleanly(argv: list[str]) -> None:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exit_:  # argparse's own errors
            status = exit_.code if isinstance(exit_.code, int) else 2
    text = err.getvalue()
    assert status in (0, 2), (argv, status, text)
    if status == 2:
        lines = text.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("bikerider: error:"), (argv, text)
        assert "Traceback" not in text
        event("error")
        return

    def refuse(constant: str) -> float:
        raise AssertionError(f"{argv}: non-strict JSON constant {constant}")

    json.loads(out.getvalue(), parse_constant=refuse)
    event(f"ok: {argv[0]}")
