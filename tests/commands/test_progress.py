"""The progress bar draws on a terminal only, never with quiet (--json) or into a pipe."""
import io

from ersfd_rig.commands.progress import Progress


class FakeTty(io.StringIO):
    def isatty(self):
        return True


class Clock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def test_quiet_when_not_a_terminal():
    stream = io.StringIO()
    with Progress("analyze", 10, stream=stream) as bar:
        for _ in range(10):
            bar.update()
    assert stream.getvalue() == "" and not bar.enabled


def test_quiet_flag_silences_a_terminal():
    stream = FakeTty()
    with Progress("analyze", 10, stream=stream, quiet=True) as bar:
        bar.update(5)
    assert stream.getvalue() == ""


def test_bar_on_a_terminal_is_rate_limited_and_ends_the_line():
    stream, clock = FakeTty(), Clock()
    with Progress("analyze", 4, stream=stream, clock=clock, min_interval=0.5) as bar:
        bar.update()          # drawn (first)
        bar.update()          # same instant: skipped
        clock.now = 1.0
        bar.update()          # drawn
        bar.update()          # same instant: skipped; close() draws it
    text = stream.getvalue()
    assert text.count("\r") == 3  # two updates and the final draw
    assert text.endswith("\n")
    assert "[" + "#" * 24 + "] 100 %" in text.splitlines()[-1].split("\r")[-1]
    assert "analyze  [######..................]  25 %  0.0 s" in text
    assert "[" + "#" * 18 + "......]  75 %  1.0 s" in text


def test_unknown_total_counts():
    stream, clock = FakeTty(), Clock()
    bar = Progress("figures", None, stream=stream, clock=clock)
    bar.update(3)
    bar.close()
    assert "figures  3  0.0 s" in stream.getvalue()
