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
