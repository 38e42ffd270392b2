"""Sweep progress: counts, rate and time left, as a bar and as JSON lines."""

from __future__ import annotations

import io
import json

from explorer.bench.progress import JsonLines, RichBar, SweepProgress


def test_rate_and_eta_count_only_the_missions_this_run_flew() -> None:
    p = SweepProgress(total=10, skipped=4)
    assert p.eta_s is None and p.per_minute == 0.0
    p.started -= 60.0  # a minute ago
    p.record("mine/frontier/none/seed0", ok=True)
    p.record("mine/frontier/none/seed1", ok=False)
    assert (p.done, p.failed, p.flown) == (1, 1, 2)
    assert abs(p.per_minute - 2.0) < 0.01
    assert abs(p.eta_s - 120.0) < 1.0  # 4 left at 2 a minute


def test_json_progress_is_one_object_per_line() -> None:
    out = io.StringIO()
    p = SweepProgress(total=2)
    view = JsonLines(out)
    p.record("a", ok=True)
    view.update(p)
    view.close(p)
    lines = [json.loads(line) for line in out.getvalue().splitlines()]
    assert [line["event"] for line in lines] == ["progress", "end"]
    assert lines[0]["done"] == 1 and lines[0]["total"] == 2 and lines[0]["last"] == "a"
    assert set(lines[0]) >= {"failed", "skipped", "per_minute", "eta_s", "elapsed_s"}


def test_the_bar_shows_done_failed_rate_and_eta() -> None:
    out = io.StringIO()
    p = SweepProgress(total=3)
    bar = RichBar(p, out)
    p.record("mine/frontier/none/seed0", ok=True)
    p.record("mine/frontier/none/seed1", ok=False)
    bar.update(p)
    bar.close(p)
    text = out.getvalue()
    assert "2/3" in text and "1 failed" in text and "/min" in text and "ETA" in text
    assert "failed: mine/frontier/none/seed1" in text
