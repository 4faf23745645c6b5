"""Route networks as data: waypoint polylines in local metres, with a lat/lon anchor.

The default network reproduces the paper's Fig. 1: two routes of about 10 km that first *cross* at
WP1 and later *merge* at WP7, after which they share the final segment to the destination (WP8).

Local frame: x east, y north, metres, origin at :attr:`RouteNetwork.anchor_latlon`. Headings are
measured counter-clockwise from east (``atan2(dy, dx)``), as in ``eq:ab_single`` where the east
velocity is ``v cos(psi)`` and the north velocity ``v sin(psi)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import torch

EARTH_RADIUS_M = 6_371_008.8


@dataclass(frozen=True)
class Route:
    """One route: an ordered polyline of named waypoints, origin first, destination last."""

    name: str
    waypoints: tuple[tuple[float, float], ...]
    labels: tuple[str, ...]

    def __post_init__(self):
        if len(self.waypoints) < 2:
            raise ValueError(f"Route {self.name!r}: needs at least 2 waypoints, got {len(self.waypoints)}")
        if len(self.labels) != len(self.waypoints):
            raise ValueError(
                f"Route {self.name!r}: {len(self.labels)} labels for {len(self.waypoints)} waypoints"
            )
        for (x0, y0), (x1, y1) in zip(self.waypoints[:-1], self.waypoints[1:]):
            if math.hypot(x1 - x0, y1 - y0) <= 0.0:
                raise ValueError(f"Route {self.name!r}: zero-length segment at ({x0}, {y0})")

    @property
    def segment_lengths(self) -> list[float]:
        pts = self.waypoints
        return [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(pts[:-1], pts[1:])]

    @property
    def length(self) -> float:
        """Along-route length from origin to destination, in metres."""
        return sum(self.segment_lengths)


@dataclass(frozen=True)
class RouteNetwork:
    """A set of routes plus the geodetic anchor of the local frame (for BlueSky export)."""

    routes: tuple[Route, ...]
    anchor_latlon: tuple[float, float] = (38.8990, -77.0490)  # George Washington University, DC

    def __post_init__(self):
        if not self.routes:
            raise ValueError("RouteNetwork.routes: at least one route is required")
        lat, lon = self.anchor_latlon
        if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
            raise ValueError(f"RouteNetwork.anchor_latlon: {self.anchor_latlon} is not a valid (lat, lon)")

    @property
    def n_routes(self) -> int:
        return len(self.routes)

    def waypoint_positions(self) -> dict[str, tuple[float, float]]:
        """Label -> position of every named waypoint of the network (shared waypoints once)."""
        out: dict[str, tuple[float, float]] = {}
        for route in self.routes:
            out.update(zip(route.labels, route.waypoints))
        return out

    def to_latlon(self, xy: torch.Tensor) -> torch.Tensor:
        """Local metres ``[..., 2]`` (east, north) to ``[..., 2]`` (lat, lon) in degrees.

        Equirectangular projection about the anchor: sub-metre accurate over a 10 km airspace.
        """
        lat0, lon0 = self.anchor_latlon
        lat = lat0 + torch.rad2deg(xy[..., 1] / EARTH_RADIUS_M)
        lon = lon0 + torch.rad2deg(xy[..., 0] / (EARTH_RADIUS_M * math.cos(math.radians(lat0))))
        return torch.stack([lat, lon], dim=-1)

    def tensors(self, device: torch.device | str = "cpu") -> "RouteTensors":
        return RouteTensors.from_network(self, device)


@dataclass
class RouteTensors:
    """Padded tensor form of a :class:`RouteNetwork`, for vectorised dynamics.

    Attributes (R routes, K = max number of waypoints):
        waypoints: ``[R, K, 2]``, padded by repeating the destination.
        n_waypoints: ``[R]``.
        remaining: ``[R, K]``, along-route distance from waypoint k to the destination.
        leg_dir: ``[R, K, 2]``, unit vector of the leg that *ends* at waypoint k (k >= 1).
        length: ``[R]``, total route length.
    """

    waypoints: torch.Tensor
    n_waypoints: torch.Tensor
    remaining: torch.Tensor
    leg_dir: torch.Tensor
    length: torch.Tensor = field(init=False)

    def __post_init__(self):
        self.length = self.remaining[:, 0]
        k = self.waypoints.shape[1]
        self._table = torch.cat([self.waypoints, self.leg_dir, self.remaining[..., None]], -1).reshape(-1, 5)
        self._k = k

    def lookup(self, route: torch.Tensor, index: torch.Tensor):
        """``(waypoint [..., 2], leg_dir [..., 2], remaining [...])`` at waypoint ``index`` of ``route``."""
        rows = self._table.index_select(0, (route * self._k + index).reshape(-1)).view(*route.shape, 5)
        return rows[..., :2], rows[..., 2:4], rows[..., 4]

    @classmethod
    def from_network(cls, network: RouteNetwork, device) -> "RouteTensors":
        k_max = max(len(r.waypoints) for r in network.routes)
        wps = torch.zeros(network.n_routes, k_max, 2, dtype=torch.float64)
        remaining = torch.zeros(network.n_routes, k_max, dtype=torch.float64)
        leg_dir = torch.zeros(network.n_routes, k_max, 2, dtype=torch.float64)
        n_wp = torch.zeros(network.n_routes, dtype=torch.long)
        for i, route in enumerate(network.routes):
            pts = torch.tensor(route.waypoints, dtype=torch.float64)
            k = pts.shape[0]
            n_wp[i] = k
            wps[i, :k] = pts
            wps[i, k:] = pts[-1]
            seg = pts[1:] - pts[:-1]
            seg_len = seg.norm(dim=-1)
            leg_dir[i, 1:k] = seg / seg_len[:, None]
            leg_dir[i, k:] = leg_dir[i, k - 1]
            tail = torch.flip(torch.cumsum(torch.flip(seg_len, [0]), 0), [0])
            remaining[i, : k - 1] = tail
        f32 = dict(device=device, dtype=torch.float32)
        return cls(wps.to(**f32), n_wp.to(device), remaining.to(**f32), leg_dir.to(**f32))


def paper_network() -> RouteNetwork:
    """The two-route network of the paper's Fig. 1 (local metres, x east, y north).

    Route A (south-west origin) and route B (north-west origin) cross at right angles at WP1, split
    around the central block (A north via WP2-WP3, B south via WP4-WP6), then merge at WP7 and share
    the final 1.5 km segment to WP8, the destination. Both routes are about 9.9 km long and reach WP1
    after the same 2.12 km, so unresolved traffic conflicts at both the crossing and the merge.
    """
    route_a = Route(
        name="A",
        waypoints=((0.0, 0.0), (1500.0, 1500.0), (3000.0, 3000.0), (5000.0, 3000.0),
                   (6500.0, 1500.0), (8000.0, 1500.0)),
        labels=("ORIG_A", "WP1", "WP2", "WP3", "WP7", "WP8"),
    )
    route_b = Route(
        name="B",
        waypoints=((0.0, 3000.0), (1500.0, 1500.0), (3000.0, 0.0), (4000.0, 0.0),
                   (5000.0, 0.0), (6500.0, 1500.0), (8000.0, 1500.0)),
        labels=("ORIG_B", "WP1", "WP4", "WP5", "WP6", "WP7", "WP8"),
    )
    return RouteNetwork(routes=(route_a, route_b))
