"""Shared fixtures: the built grid and an empty demand for crafted-state tests."""

from __future__ import annotations

from pathlib import Path

import pytest

from sb3_tsc.scenario import GridSpec, build_grid


@pytest.fixture(scope="session")
def grid_net(tmp_path_factory) -> Path:
    return build_grid(GridSpec(), tmp_path_factory.mktemp("grid"))


@pytest.fixture(scope="session")
def empty_routes(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("routes") / "empty.rou.xml"
    path.write_text('<routes>\n    <vType id="car" length="5" minGap="2"/>\n</routes>\n')
    return path


@pytest.fixture
def own_sumocfg(tmp_path, grid_net):
    """Writes a user's scenario in ``tmp_path``: a copy of the grid net, one flow from ``In11`` to
    ``Out11`` (0.2 veh/s between ``begin`` and ``end``) and a ``run.sumocfg`` naming both, with
    ``time`` (e.g. ``<begin value="25200"/>``) in its ``<time>`` section; returns its path."""
    import shutil

    def make(begin: float = 0.0, end: float = 2000.0, time: str = "") -> Path:
        shutil.copy(grid_net, tmp_path / "net.net.xml")
        (tmp_path / "demand.rou.xml").write_text(
            '<routes>\n  <vType id="car" length="5" minGap="2"/>\n'
            f'  <flow id="f" type="car" begin="{begin:g}" end="{end:g}" from="In11_X11" to="X41_Out11" probability="0.2"/>\n</routes>\n'
        )
        cfg = tmp_path / "run.sumocfg"
        section = f"<time>{time}</time>" if time else ""
        cfg.write_text(f'<configuration><input><net-file value="net.net.xml"/><route-files value="demand.rou.xml"/></input>{section}</configuration>')
        return cfg

    return make
