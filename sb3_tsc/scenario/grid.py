"""The Manhattan-style grid of the thesis (section 5.2), built with SUMO's ``netconvert``.

Rows carry one-way eastbound traffic, columns one-way southbound traffic. On row roads vehicles
go straight or turn right (south); on column roads straight or turn left (east). Every road has
two lanes: on rows the right lane is shared straight/right, on columns the left lane is shared
straight/left, as the thesis's channelisation (its Fig. 15) describes. Dummy origins lie one block
upstream of the first row/column, exits one block past the last.

Naming follows the thesis tables: intersection ``X<r><c>`` (row r from the top, column c from
the left, both from 1), row origins ``In0<r>``, column origins ``In1<c>``, exits ``Out0<r>`` and
``Out1<c>``. When a dimension exceeds 9 the intersection id gets a separator (``X1_12``) so ids
stay unique. Edges are named ``<from>_<to>``.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

from sb3_tsc.errors import ConfigError
from sb3_tsc.sumo_tools import run_tool


MAX_GRID_SIDE = 30
"""Most rows (and columns) of the built-in grid."""


@dataclass(frozen=True)
class GridSpec:
    """Geometry of a Manhattan grid.

    Parameters
    ----------
    rows, cols:
        Number of intersection rows and columns (thesis: 4 x 4).
    block_m:
        Distance between adjacent intersections, and from an origin to the first intersection.
    speed_limit_kmh:
        Speed limit of every road.
    lanes:
        Lanes per road.
    """

    rows: int = 4
    cols: int = 4
    block_m: float = 150.0
    speed_limit_kmh: float = 40.0
    lanes: int = 2

    def __post_init__(self) -> None:
        if self.rows < 1 or self.cols < 1:
            raise ConfigError(f"grid size {self.rows}x{self.cols} is invalid; rows and cols must be >= 1")
        if max(self.rows, self.cols) > MAX_GRID_SIDE:
            # each light is an agent with its own learner: beyond this a run takes hours per episode
            raise ConfigError(
                f"grid size {self.rows}x{self.cols} is above the built-in grid's {MAX_GRID_SIDE}x{MAX_GRID_SIDE}; "
                "give fewer --rows/--cols, or build a larger network with SUMO's netgenerate and pass --net"
            )
        if self.block_m <= 0 or self.speed_limit_kmh <= 0:
            raise ConfigError("grid block_m and speed_limit_kmh must be positive")
        if self.lanes < 1:
            raise ConfigError(f"grid lanes={self.lanes} is invalid; use at least 1 lane")

    # -- names ---------------------------------------------------------------------------------
    def intersection_id(self, row: int, col: int) -> str:
        """Traffic-light / junction id of the intersection at (row, col), 1-based."""
        if max(self.rows, self.cols) > 9:
            return f"X{row}_{col}"
        return f"X{row}{col}"

    @staticmethod
    def row_origin(row: int) -> str:
        return f"In0{row}"

    @staticmethod
    def col_origin(col: int) -> str:
        return f"In1{col}"

    @staticmethod
    def row_exit(row: int) -> str:
        return f"Out0{row}"

    @staticmethod
    def col_exit(col: int) -> str:
        return f"Out1{col}"

    def intersection_ids(self) -> list[str]:
        """All intersection ids, row by row."""
        return [self.intersection_id(r, c) for r in range(1, self.rows + 1) for c in range(1, self.cols + 1)]

    def row_nodes(self, row: int) -> list[str]:
        """Nodes along row ``row`` from its origin to its exit."""
        inner = [self.intersection_id(row, c) for c in range(1, self.cols + 1)]
        return [self.row_origin(row), *inner, self.row_exit(row)]

    def col_nodes(self, col: int) -> list[str]:
        """Nodes along column ``col`` from its origin to its exit."""
        inner = [self.intersection_id(r, col) for r in range(1, self.rows + 1)]
        return [self.col_origin(col), *inner, self.col_exit(col)]

    def origin_edge(self, name: str) -> str:
        """The departure edge of an origin such as ``In01``."""
        nodes = self._line_of(name)
        return f"{nodes[0]}_{nodes[1]}"

    def exit_edge(self, name: str) -> str:
        """The arrival edge of an exit such as ``Out11``."""
        nodes = self._line_of(name)
        return f"{nodes[-2]}_{nodes[-1]}"

    def _line_of(self, name: str) -> list[str]:
        kind = name.rstrip("0123456789")
        digits = name[len(kind):]
        if kind not in ("In", "Out") or len(digits) < 2 or digits[0] not in "01":
            raise ConfigError(f"'{name}' is not an origin or exit name; use In0<r>, In1<c>, Out0<r> or Out1<c>")
        index = int(digits[1:])
        if digits[0] == "0":
            if not 1 <= index <= self.rows:
                raise ConfigError(f"'{name}' refers to row {index}, but the grid has {self.rows} rows")
            return self.row_nodes(index)
        if not 1 <= index <= self.cols:
            raise ConfigError(f"'{name}' refers to column {index}, but the grid has {self.cols} columns")
        return self.col_nodes(index)

    # -- plain XML inputs for netconvert -------------------------------------------------------
    def _coords(self) -> dict[str, tuple[float, float]]:
        b = self.block_m
        xy: dict[str, tuple[float, float]] = {}
        for r in range(1, self.rows + 1):
            xy[self.row_origin(r)] = (0.0, -r * b)
            xy[self.row_exit(r)] = ((self.cols + 1) * b, -r * b)
            for c in range(1, self.cols + 1):
                xy[self.intersection_id(r, c)] = (c * b, -r * b)
        for c in range(1, self.cols + 1):
            xy[self.col_origin(c)] = (c * b, 0.0)
            xy[self.col_exit(c)] = (c * b, -(self.rows + 1) * b)
        return xy

    def nodes_xml(self) -> str:
        inner = set(self.intersection_ids())
        lines = ['<nodes>']
        for node, (x, y) in self._coords().items():
            kind = "traffic_light" if node in inner else "priority"
            lines.append(f'    <node id="{node}" x="{x:.2f}" y="{y:.2f}" type="{kind}"/>')
        lines.append("</nodes>")
        return "\n".join(lines) + "\n"

    def edges_xml(self) -> str:
        speed = self.speed_limit_kmh / 3.6
        lines = ["<edges>"]
        lines_of = [self.row_nodes(r) for r in range(1, self.rows + 1)]
        lines_of += [self.col_nodes(c) for c in range(1, self.cols + 1)]
        for nodes in lines_of:
            for a, b in zip(nodes, nodes[1:]):
                lines.append(
                    f'    <edge id="{a}_{b}" from="{a}" to="{b}" numLanes="{self.lanes}" speed="{speed:.4f}"/>'
                )
        lines.append("</edges>")
        return "\n".join(lines) + "\n"

    def connections_xml(self) -> str:
        """Explicit lane-to-lane connections so the movements are exactly the thesis's."""
        top = self.lanes - 1
        lines = ["<connections>"]
        for r in range(1, self.rows + 1):
            for c in range(1, self.cols + 1):
                row = self.row_nodes(r)
                col = self.col_nodes(c)
                west, east = f"{row[c - 1]}_{row[c]}", f"{row[c]}_{row[c + 1]}"
                north, south = f"{col[r - 1]}_{col[r]}", f"{col[r]}_{col[r + 1]}"
                for lane in range(self.lanes):
                    lines.append(f'    <connection from="{west}" to="{east}" fromLane="{lane}" toLane="{lane}"/>')
                    lines.append(f'    <connection from="{north}" to="{south}" fromLane="{lane}" toLane="{lane}"/>')
                # right turn from the rightmost row lane, left turn from the leftmost column lane
                lines.append(f'    <connection from="{west}" to="{south}" fromLane="0" toLane="0"/>')
                lines.append(f'    <connection from="{north}" to="{east}" fromLane="{top}" toLane="{top}"/>')
        lines.append("</connections>")
        return "\n".join(lines) + "\n"


def build_grid(spec: GridSpec, out_dir: str | Path) -> Path:
    """Write the grid's network to ``out_dir/grid.net.xml`` with ``netconvert`` and return its path.

    The build is deterministic; when the folder already holds a network built from the same
    spec it is reused.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    net = out / "grid.net.xml"
    stamp = out / "grid.spec.json"
    wanted = json.dumps(asdict(spec), sort_keys=True)
    if net.is_file() and stamp.is_file() and stamp.read_text() == wanted:
        return net
    (out / "grid.nod.xml").write_text(spec.nodes_xml())
    (out / "grid.edg.xml").write_text(spec.edges_xml())
    (out / "grid.con.xml").write_text(spec.connections_xml())
    tmp = out / "grid.net.xml.tmp"
    run_tool(
        "netconvert",
        [
            "--node-files", "grid.nod.xml",
            "--edge-files", "grid.edg.xml",
            "--connection-files", "grid.con.xml",
            "--output-file", tmp.name,
            "--no-turnarounds", "true",
            "--tls.default-type", "static",
            "--offset.disable-normalization", "true",
            "--no-warnings", "true",
        ],
        cwd=out,
    )
    tmp.replace(net)
    stamp.write_text(wanted)
    return net
