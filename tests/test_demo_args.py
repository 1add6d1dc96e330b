"""`run_demo` refuses bad arguments before it creates or writes anything."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

import dhkin
from dhkin.demo import run_demo


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"hold": float("nan")}, "hold: got nan, expected a finite time >= 0"),
        ({"hold": -1.0}, "hold: got -1.0"),
        ({"hold": "2"}, "hold: got '2'"),
        ({"live": "yes"}, "live: got 'yes', expected True or False"),
        ({"playback_speed": 0.0}, "playback_speed: got 0.0, expected a finite number > 0"),
        ({"playback_speed": float("inf")}, "playback_speed: got inf"),
    ],
)
def test_bad_arguments_leave_no_folder(
    tmp_path: Path, kwargs: dict[str, Any], message: str
) -> None:
    out = tmp_path / "demo"
    with pytest.raises(dhkin.InvalidInputError, match=message):
        run_demo(out, **kwargs)
    assert not out.exists()


def test_an_output_path_that_is_a_file_is_refused_and_kept(tmp_path: Path) -> None:
    out = tmp_path / "notes.txt"
    out.write_text("mine")
    with pytest.raises(dhkin.InvalidInputError, match="expected a folder"):
        run_demo(out)
    assert out.read_text() == "mine"
