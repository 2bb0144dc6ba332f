"""The robot's supports: the plan from the person's contacts, the support polygon, the CoM limit over
it, and the stance → swing → landing → stance state of each foot (robot layer: mink).

The robot cannot jump or run (position servos, 1.6 kg): :func:`plan_supports` keeps both feet down
through the person's flight phases and in the single supports next to them; :class:`Supports` lifts a
foot only once the CoM rests over the other and puts it down flat.
"""

from __future__ import annotations

import mink
import mujoco
import numpy as np

from ..contacts import WALK_FLIGHT
from ..joints import SIDES, other_side

__all__ = ["support_polygon", "polygon_margin", "SupportPolygonLimit", "SupportPolygons", "plan_supports",
           "Supports", "LANDED_M"]

#: A landing foot stands once its sole's highest corner is this close to the floor (m).
LANDED_M = 0.0015


def support_polygon(points) -> np.ndarray:
    """The convex hull (counter-clockwise, (n, 2)) of points (k, 2 or 3) on the floor."""
    p = np.unique(np.round(np.asarray(points, float)[:, :2], 12), axis=0)
    if len(p) < 3:
        return p
    p = p[np.lexsort((p[:, 1], p[:, 0]))]

    def half(pts):
        h = []
        for q in pts:
            while len(h) >= 2 and ((h[-1][0] - h[-2][0]) * (q[1] - h[-2][1])
                                   - (h[-1][1] - h[-2][1]) * (q[0] - h[-2][0])) <= 0:
                h.pop()
            h.append(q)
        return h

    lower, upper = half(p), half(p[::-1])
    return np.array(lower[:-1] + upper[:-1])


def _edges(poly):
    """Outward unit normals N (n, 2) and offsets d (n,): inside ⇔ N x ≤ d."""
    a, b = poly, np.roll(poly, -1, axis=0)
    e = b - a
    n = np.stack([e[:, 1], -e[:, 0]], axis=1)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return n, np.sum(n * a, axis=1)


def polygon_margin(point, poly) -> float:
    """Signed distance from a point (x, y) to the polygon's boundary: > 0 inside, < 0 outside (m)."""
    N, d = _edges(np.asarray(poly, float))
    x = np.asarray(point, float)[:2]
    inside = d - N @ x
    if np.all(inside >= 0):
        return float(inside.min())
    # outside: the distance to the nearest edge segment
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    s = np.clip(np.sum((x - a) * ab, axis=1) / np.sum(ab * ab, axis=1), 0.0, 1.0)
    return -float(np.min(np.linalg.norm(a + s[:, None] * ab - x, axis=1)))


class SupportPolygonLimit(mink.Limit):
    """The centre of mass over a support polygon, shrunk by ``margin``: N (c + J_c Δq)_xy ≤ d − margin.

    Where the CoM is outside already, the bound asks it to come back by ``gain`` of the distance per
    step (a mink limit in the manner of ``ConfigurationLimit``).
    """

    def __init__(self, margin: float = 0.004, gain: float = 0.5):
        self.margin = margin
        self.gain = gain
        self.N = None
        self.d = None

    def set_polygon(self, poly):
        N, d = _edges(np.asarray(poly, float))
        self.N, self.d = N, d - self.margin

    def compute_qp_inequalities(self, configuration, dt):
        if self.N is None:
            return mink.Constraint()
        jac = np.empty((3, configuration.nv))
        mujoco.mj_jacSubtreeCom(configuration.model, configuration.data, jac, 1)
        c = configuration.data.subtree_com[1][:2]
        G = self.N @ jac[:2]
        h = self.gain * (self.d - self.N @ c)
        return mink.Constraint(G=G, h=h)


class SupportPolygons:
    """The support polygon of some soles where their tasks hold them: computed from the soles' corners
    when first asked for, and again when asked for other soles or once a sole's target has moved (a
    landing).  One polygon is kept, keyed by the soles and their targets' values."""

    def __init__(self, robot, data, feet):
        self.robot, self.data, self.feet = robot, data, feet
        self._key, self._poly = None, None

    def __call__(self, sides) -> np.ndarray:
        key = (tuple(sides), b"".join(self.feet[s].transform_target_to_world.wxyz_xyz.tobytes() for s in sides))
        if key != self._key:
            self._key = key
            self._poly = support_polygon(np.vstack([self.robot.sole_corners(self.data, s) for s in sides]))
        return self._poly


def _runs(mask):
    """(start, stop) of the runs of True in a boolean array."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    e = np.flatnonzero(np.diff(m.astype(int)))
    return list(zip(e[::2], e[1::2], strict=True))


def plan_supports(contacts, T, dt, min_single_s):
    """The supports the robot plans for, from the person's.

    The robot cannot jump or run: through a flight phase (both of the person's feet up) both of its
    feet stay down, and so does a foot whose lift begins or ends in flight (the steps of a jog, the
    uneven landings of a jumping jack: no time to move the weight across).  Single supports shorter
    than ``min_single_s`` become double too.  Returns the plan (side → (T,) bool, the foot wanted
    down) and the share of flight frames."""
    c = {s: np.asarray(contacts[s], bool) for s in SIDES}
    flight = ~(c["l"] | c["r"])
    want = {s: np.ones(T, bool) for s in SIDES}
    n_min = int(round(min_single_s / dt))
    for s in SIDES:
        for a, b in _runs(~c[s]):
            near_flight = flight[a:b].any() or (a > 0 and flight[a - 1]) or (b < T and flight[b])
            if not near_flight and b - a >= n_min:
                want[s][a:b] = False
    return want, float(flight.mean())


def planned_supports(person, contacts, T, dt, settings):
    """:func:`plan_supports` of ``contacts`` (default the person's); both feet down throughout without
    a person, with ``keep_feet_down``, or for a person who jumps or runs (flight over
    :data:`imitlab.contacts.WALK_FLIGHT`: a cadence the robot cannot shift its weight in)."""
    if contacts is None:
        contacts = person.contact if person is not None else {s: np.ones(T, bool) for s in SIDES}
    want, flight_share = plan_supports(contacts, T, dt, settings.min_single_s)
    if settings.keep_feet_down or person is None or flight_share > WALK_FLIGHT:
        want = {s: np.ones(T, bool) for s in SIDES}
    return want, flight_share


class Supports:
    """Each foot's state, ``"stance"``, ``"swing"`` or ``"landing"``, frame by frame, and what it cost:
    the lifts (side, frame), their waits for the CoM, the frames a foot stayed down against the plan.

    A foot in stance lifts where the plan wants it up, the other foot stands, the CoM's path has
    settled and the CoM is ``lift_margin`` inside the other sole; a swinging foot lands where the plan
    wants it down, and stands once its sole is flat on the floor (:data:`LANDED_M`)."""

    def __init__(self, want, dt, lift_margin):
        self.want, self.dt, self.lift_margin = want, dt, lift_margin
        self.state = {s: "stance" for s in SIDES}
        self.kept_down = {s: 0 for s in SIDES}
        self.delays = {s: [] for s in SIDES}
        self.waiting = {s: 0 for s in SIDES}
        self.lift_frames = []

    @property
    def stance(self) -> list:
        return [s for s in SIDES if self.state[s] == "stance"]

    @property
    def lifted(self) -> list:
        return [s for s in SIDES if self.state[s] != "stance"]

    def update(self, k, record, settled, com_margin_over, sole_down, plant):
        """Frame ``k``'s states.  ``com_margin_over(side)``: the CoM's margin inside that sole (m);
        ``sole_down(side)``: the landing sole touches; ``plant(side)``: hold it where it landed."""
        for s in SIDES:
            o = other_side(s)
            if self.state[s] == "stance" and not self.want[s][k]:
                if self.state[o] == "stance" and settled and com_margin_over(o) >= self.lift_margin:
                    self.state[s] = "swing"
                    if record:
                        self.delays[s].append(self.waiting[s] * self.dt)
                        self.lift_frames.append((s, int(k)))
                    self.waiting[s] = 0
                else:
                    self.waiting[s] += 1
                    self.kept_down[s] += record
            elif self.state[s] == "swing" and self.want[s][k]:
                self.state[s] = "landing"
            if self.state[s] == "landing" and sole_down(s):
                self.state[s] = "stance"
                plant(s)

    def report(self, T) -> dict:
        return {"kept_down_share": {s: self.kept_down[s] / T for s in SIDES},
                "lifts": {s: len(self.delays[s]) for s in SIDES}, "lift_frames": self.lift_frames,
                "lift_delay_s": {s: float(np.mean(self.delays[s])) if self.delays[s] else 0.0 for s in SIDES}}
