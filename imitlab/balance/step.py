"""The balance step: a retargeted motion made performable standing, frame by frame (robot layer).

:func:`balance` runs, per frame: the supports (:class:`~imitlab.balance.supports.Supports`), the CoM's
path (:class:`~imitlab.balance.com.ComPath`), the targets and the QP steps
(:class:`~imitlab.balance.tasks.Tasks`), and records the angles (with each servo's sag added), the
floating base, the supporting feet and the CoM's margin.  :func:`balance_and_perform` performs the
result in MuJoCo and, where the robot falls, balances again with the next of :data:`RUNGS`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DataError
from ..joints import JOINT_NAMES, SIDES
from ..robot import Robot, from_mujoco
from .com import ComPath
from .person import Person
from .settings import RUNGS, BalanceSettings
from .supports import SupportPolygons, Supports, planned_supports, polygon_margin
from .tasks import Tasks

__all__ = ["Balanced", "balance", "balance_and_perform"]


@dataclass
class Balanced:
    """A balanced motion: the angles to perform and what the balance step did.

    Attributes
    ----------
    q : ndarray (T, 17)
        Joint angles, degrees, within the limits and the servo speed.
    base : ndarray (T, 7)
        The floating base the kinematics put the robot at (x, y, z, qw, qx, qy, qz).
    contact : dict side → ndarray (T,) of bool
        The robot's supporting feet.
    com_margin_mm : ndarray (T,)
        The kinematic CoM's distance inside the support polygon.
    report : dict
        See :func:`balance`.
    """

    q: np.ndarray
    base: np.ndarray
    contact: dict
    com_margin_mm: np.ndarray
    report: dict


class _Recording:
    """What :func:`balance` keeps of each recorded frame."""

    def __init__(self, T):
        self.q = np.empty((T, len(JOINT_NAMES)))
        self.base = np.empty((T, 7))
        self.contact = {s: np.zeros(T, bool) for s in SIDES}
        self.margins = np.empty(T)
        self.fallbacks = 0

    def store(self, k, tasks, state, stance, polygons, compensate_sag):
        d, rob = tasks.data, tasks.robot
        self.q[k] = from_mujoco(d.qpos[rob.adr])
        if compensate_sag:
            self.q[k] += rob.sag_deg(d, _weight_share(d, tasks, stance))
        self.base[k] = d.qpos[:7]
        for s in SIDES:
            self.contact[s][k] = state[s] == "stance"
        self.margins[k] = 1000 * polygon_margin(d.subtree_com[1], polygons(stance))


def _weight_share(d, tasks, stance) -> dict:
    """Each supporting foot's share of the weight: on both, where the CoM lies between their centres."""
    if len(stance) != 2:
        return {stance[0]: 1.0}
    c = d.subtree_com[1][:2]
    pl, pr = tasks.sole_centre("l"), tasks.sole_centre("r")
    u = pr - pl
    x = float(np.clip(np.dot(c - pl, u) / max(np.dot(u, u), 1e-12), 0.0, 1.0))
    return {"l": 1.0 - x, "r": x}


def _person_at(person, k):
    """The person's hand and foot vectors at frame ``k`` (side → (3,)), or (None, None)."""
    if person is None:
        return None, None
    return {s: person.hand[s][k] for s in SIDES}, {s: person.foot[s][k] for s in SIDES}


def _frames(T, warm, periodic) -> list:
    """The frames stepped through: the warm-up (the cycle's last ``warm`` frames, or the first frame
    held), then every frame."""
    lead_in = list(range(T - warm, T)) if periodic else [0] * warm
    return lead_in + list(range(T))


def balance(t, q_deg, person: Person | None = None, *, robot: Robot | None = None, contacts=None,
            settings: BalanceSettings | None = None, **changes) -> Balanced:
    """Make a motion performable standing: posture, hands and feet, CoM over the support, limits.

    A periodic motion (a rhythmic cut): the robot starts standing straight on both feet
    ``warmup_s`` before the end of the cycle, steps through to the end (not recorded), then through
    the whole cycle, so the first frame continues from the last.  Otherwise (``periodic=False``) it
    steps from standing into the first frame for ``warmup_s``.

    Parameters
    ----------
    t : array_like (T,)
        Frame times, s (uniform).
    q_deg : array_like (T, 17)
        The retargeted (or imitative) joint angles, degrees.
    person : Person, optional
        The person's hand and foot vectors and foot contacts per frame; without it the feet stay
        down and only the posture, the torso and the CoM are followed.
    contacts : dict side → (T,) bool, optional
        The supports to plan for (default the person's).
    settings : BalanceSettings, optional
        Default the defaults; ``**changes`` change some of them by name (``periodic=False``).

    Returns
    -------
    Balanced
        ``report``: ``flight_share`` (frames the person has both feet up), ``kept_down_share``
        (per side: frames the person's foot is up and the robot's down), ``lifts`` and
        ``lift_delay_s`` (per side: the robot's lifts, and their mean wait for the CoM),
        ``lift_frames`` (side and frame of each lift, in order), ``min_com_margin_mm``,
        ``qp_fallbacks`` (steps solved without the support polygon) and ``keep_feet_down``.
    """
    st = BalanceSettings.make(settings, **changes)
    rob = robot or Robot()
    t = np.asarray(t, float)
    q_in = np.clip(np.asarray(q_deg, float), rob.lo, rob.hi)
    T = len(t)
    dt = float(np.median(np.diff(t))) if T > 1 else 0.02
    if person is not None and len(person) != T:
        raise DataError(f"the person has {len(person)} frames, the motion {T}")
    want, flight_share = planned_supports(person, contacts, T, dt, st)
    tasks = Tasks(rob, st)
    tasks.stand()
    polygons = SupportPolygons(rob, tasks.data, tasks.feet)
    supports, path, rec = Supports(want, dt, st.lift_margin), ComPath(want, dt, st), _Recording(T)
    warm = min(T, int(round(st.warmup_s / dt)))
    for i, k in enumerate(_frames(T, warm, st.periodic)):
        record = i >= warm
        supports.update(k, record, path.settled(k),
                        com_margin_over=lambda o: polygon_margin(tasks.data.subtree_com[1], polygons([o])),
                        sole_down=tasks.sole_down, plant=tasks.plant)
        stance = supports.stance
        ref = path.reference(k, path.goal(k, stance, tasks.sole_centre), tasks.com_xy())
        tasks.set_frame(q_in[k], ref, polygons(stance))
        hand, foot = _person_at(person, k)
        fallbacks = tasks.solve(supports.state, hand, foot, dt=dt)
        if record:
            rec.fallbacks += fallbacks
            rec.store(k, tasks, supports.state, stance, polygons, st.compensate_sag)
    rep = {"flight_share": flight_share, **supports.report(T), "min_com_margin_mm": float(rec.margins.min()),
           "qp_fallbacks": int(rec.fallbacks), "keep_feet_down": bool(st.keep_feet_down)}
    return Balanced(np.clip(rec.q, rob.lo, rob.hi), rec.base, rec.contact, rec.margins, rep)


def _changes(rung) -> dict:
    """A rung's settings that differ from the defaults (a BalanceSettings, or a dict of them)."""
    return rung.changes() if isinstance(rung, BalanceSettings) else dict(rung)


def balance_and_perform(items, *, robot: Robot | None = None, rungs=RUNGS, settings: BalanceSettings | None = None,
                        **changes) -> list:
    """Balance several motions and perform them in MuJoCo; a motion that falls is balanced again
    with the next, more careful settings (:data:`RUNGS`) until it stands.

    Parameters
    ----------
    items : list of (t, q_deg, Person or None)
    rungs : sequence of BalanceSettings
        Each rung's settings that differ from the defaults are applied over ``settings`` (with
        ``**changes``), which hold for every rung.

    Returns
    -------
    list of (Balanced, SimResult)
        ``Balanced.report["rung"]`` is the index of the settings that stood (or the last tried),
        ``report["settings"]`` that rung's settings that differ from the defaults.
    """
    from ..sim import perform_many

    rob = robot or Robot()
    base = BalanceSettings.make(settings, **changes)
    out = [None] * len(items)
    todo = list(range(len(items)))
    for r, rung in enumerate(rungs):
        extra = _changes(rung)
        st = base.replace(**extra)
        done = [balance(items[i][0], items[i][1], items[i][2], robot=rob, settings=st) for i in todo]
        sims = perform_many([(items[i][0], b.q) for i, b in zip(todo, done, strict=True)],
                            bases=[b.base[0] for b in done])
        left = []
        for i, b, s in zip(todo, done, sims, strict=True):
            b.report["rung"], b.report["settings"] = r, dict(extra)
            out[i] = (b, s)
            if not s.upright:
                left.append(i)
        todo = left
        if not todo:
            break
    return out
