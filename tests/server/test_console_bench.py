"""/api/bench: the stores under the bench folder, a store's Table I and missions, its figures, and one
mission's curve and track; unknown names are 404s naming what is missing."""

from __future__ import annotations

import pytest
from bench_fixtures import make_store
from console_fixtures import make_client  # noqa: F401 (fixture)


@pytest.fixture(scope="module")
def bench_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench")
    make_store(root / "demo")
    (root / "not-a-store").mkdir()
    return root


def test_the_stores_of_the_bench_folder_are_listed(make_client, bench_dir) -> None:  # noqa: F811
    client = make_client(bench_dir=bench_dir)
    stores = client.get("/api/bench/stores").json()
    assert [s["name"] for s in stores] == ["demo"]
    assert stores[0]["missions"] == 2 and stores[0]["failed"] == 1


def test_a_store_gives_its_table_and_missions(make_client, bench_dir) -> None:  # noqa: F811
    client = make_client(bench_dir=bench_dir)
    detail = client.get("/api/bench/stores/demo").json()
    table = {(r["label"], r["strategy"]): r for r in detail["table"]}
    assert set(table) == {("corridor none", "frontier"), ("corridor none", "nearest"), ("corridor none", "semantic")}
    frontier = table[("corridor none", "frontier")]
    assert frontier["missions"] == 1 and frontier["coverage"] > 0.9 and frontier["path_over_oracle"] > 0
    semantic = table[("corridor none", "semantic")]
    assert (semantic["missions"], semantic["failed"], semantic["coverage"]) == (0, 1, None)
    statuses = sorted(m["status"] for m in detail["missions"])
    assert statuses == ["failed", "ok", "ok"]


def test_a_mission_gives_its_curve_and_track(make_client, bench_dir) -> None:  # noqa: F811
    client = make_client(bench_dir=bench_dir)
    missions = client.get("/api/bench/stores/demo").json()["missions"]
    flown = next(m for m in missions if m["status"] == "ok")
    detail = client.get(f"/api/bench/stores/demo/missions/{flown['key']}").json()
    assert detail["mission"]["key"] == flown["key"]
    assert detail["curve"][-1][1] == pytest.approx(flown["coverage"], abs=0.02)
    assert len(detail["track"]) > 2 and all(len(p) == 4 for p in detail["track"])
    r = client.get(f"/api/bench/stores/demo/missions/{'0' * 32}")
    assert r.status_code == 404 and "no mission" in r.json()["detail"]


def test_the_figures_are_the_stores_report(make_client, bench_dir) -> None:  # noqa: F811
    client = make_client(bench_dir=bench_dir)
    names = client.get("/api/bench/stores/demo/figures").json()
    assert names[:2] == ["fig7_time.png", "fig8_volume.png"] and "coverage_corridor_none.png" in names
    png = client.get("/api/bench/stores/demo/figures/fig7_time.png")
    assert png.status_code == 200 and png.content.startswith(b"\x89PNG")
    assert client.get("/api/bench/stores/demo/figures/nothing.png").status_code == 404


def test_unknown_or_bad_store_names_are_refused(make_client, bench_dir) -> None:  # noqa: F811
    client = make_client(bench_dir=bench_dir)
    assert client.get("/api/bench/stores/not-a-store").status_code == 404
    assert client.get("/api/bench/stores/nowhere").status_code == 404
    assert client.get("/api/bench/stores/..%2F..").status_code in (404, 422)
    assert client.get("/api/bench/stores/demo/missions/xyz").status_code == 422


def test_without_a_bench_folder_there_are_no_stores(make_client) -> None:  # noqa: F811
    assert make_client().get("/api/bench/stores").json() == []
