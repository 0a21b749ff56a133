"""``bracketalg.progress.Progress``: bar on a terminal, whole lines otherwise, quiet on demand."""

from __future__ import annotations

import io

from bracketalg.progress import Progress


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_quiet_writes_nothing():
    out = io.StringIO()
    with Progress("job", total=3, quiet=True, stream=out, interval=0) as bar:
        bar.update()
        bar.write("a line")
    assert out.getvalue() == ""


def test_lines_off_a_terminal_are_throttled_and_the_last_one_is_written():
    out = io.StringIO()
    with Progress("job", total=100, unit="item", stream=out, interval=3600) as bar:
        for _ in range(99):
            bar.update()
    lines = out.getvalue().splitlines()
    assert "\r" not in out.getvalue()
    assert len(lines) == 1 and lines[0].startswith("job: 99/100 items")  # closed early: once
    out = io.StringIO()
    with Progress("job", total=4, stream=out, interval=3600) as bar:
        for _ in range(4):
            bar.update()
    assert out.getvalue().splitlines()[-1].startswith("job: 4/4 steps")


def test_unknown_total_and_status():
    out = io.StringIO()
    with Progress("scan", stream=out, interval=0) as bar:
        bar.set_status("warming up")
        bar.update(2, status="half")
    assert out.getvalue().splitlines()[-1].startswith("scan: 2 steps, half")


def test_a_terminal_gets_a_bar_whose_messages_stay_whole():
    out = _Terminal()
    with Progress("job", total=2, stream=out) as bar:
        bar.update()
        bar.write("degree 1: dimension 0")
        bar.update()
    text = out.getvalue()
    assert "degree 1: dimension 0\n" in text and "2/2" in text and text.endswith("\n")
