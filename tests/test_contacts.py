"""The person's feet on the ground (imitlab.contacts): the floor under each foot, still and moving feet,
standing frames, and the slow contact height measured again from every capture imitlab is tested on."""

from pathlib import Path

import numpy as np
import pytest

from imitlab.bodyframe import person_frame
from imitlab.contacts import (
    CONTACT_HEIGHT,
    CONTACT_HEIGHT_SLOW,
    CONTACT_SPEED,
    FLOOR_CELL,
    STANDING_NOISE_SD,
    foot_contact,
    foot_tracks,
    standing,
    standing_heights,
)
from imitlab.io.mocap import read_amc, read_asf, read_bvh

DATA = Path(__file__).parent / "data"
RATE = 100.0


def stepping(tilt_deg=0.5, steps=10, step_len=0.8, leg=1.0):
    """Two feet stepping forward along +x over a floor that rises by ``tilt_deg``: each foot stands
    still (0.6 s), then swings 2·step_len forward in 0.4 s, lifted by up to 0.15 leg; the feet alternate
    with double support between.  Returns the tracks (side → ankle, toe), the true contacts by height
    (the lift below the contact height) and the leg."""
    period = 1.0
    T = int(steps * period * RATE)
    t = np.arange(T) / RATE
    slope = np.tan(np.radians(tilt_deg))
    tracks, truth = {}, {}
    for s, offset in (("l", 0.0), ("r", 0.5)):
        phase = ((t / period) + offset) % 1.0
        cycle = np.floor((t / period) + offset)
        swing = phase >= 0.6
        u = np.where(swing, (phase - 0.6) / 0.4, 0.0)  # 0 … 1 through the swing
        x = 2 * step_len * (cycle + np.where(swing, 0.5 - 0.5 * np.cos(np.pi * u), 0.0))
        y = np.full(T, 0.15 if s == "l" else -0.15)
        lift = 0.15 * leg * np.sin(np.pi * u) * swing
        ankle = np.column_stack([x, y, slope * x + 0.08 * leg + lift])
        toe = ankle + [0.15 * leg, 0.0, -0.05 * leg]
        tracks[s], truth[s] = (ankle, toe), lift < CONTACT_HEIGHT * leg
    return tracks, truth, leg


def test_the_floor_under_each_foot_follows_a_floor_that_is_not_level():
    tracks, truth, leg = stepping(tilt_deg=0.5)
    flight, agree = {}, {}
    for mode, cell in (("local", None), ("one level", 1e9)):
        cs = {}
        for s, (ankle, toe) in tracks.items():  # by the height alone; one cell for all: one floor level
            _, cs[s] = foot_contact(ankle, toe, leg, RATE, slow_height=CONTACT_HEIGHT, cell=cell or FLOOR_CELL)
        flight[mode] = float(np.mean(~(cs["l"] | cs["r"])))
        agree[mode] = float(np.mean([np.mean(cs[s] == truth[s]) for s in cs]))
    # 16 legs of travel at 0.5°: 0.14 leg of rise, four times the contact height
    assert flight["local"] == 0.0 and agree["local"] > 0.98, (flight, agree)
    assert flight["one level"] > 0.2 and agree["one level"] < 0.8, (flight, agree)


def test_a_still_foot_stands_higher_than_a_moving_one():
    """Flat on the floor, then still 6% of the leg higher (a planted heel, or a squat's kinematics), then
    just as high and moving at 1 leg length per second (circling), then flat again."""
    T, leg = 200, 1.0
    ankle = np.zeros((T, 3))
    ankle[50:150, 2] = 0.06
    w = np.arange(50) / RATE * 20.0
    ankle[100:150, 0], ankle[100:150, 1] = 0.05 * np.cos(w), 0.05 * np.sin(w)
    toe = ankle + [0.15, 0.0, 0.0]
    h, c = foot_contact(ankle, toe, leg, RATE)
    assert CONTACT_HEIGHT < 0.06 < CONTACT_HEIGHT_SLOW and abs(h[60] - 0.06) < 1e-9
    assert c[:48].all() and c[52:98].all() and not c[102:148].any() and c[152:].all()  # (a jump between)
    # above the slow height a still foot is up (a knee raise held at its top)
    ankle[50:100, 2] = 1.2 * CONTACT_HEIGHT_SLOW
    _, c = foot_contact(ankle, ankle + [0.15, 0.0, 0.0], leg, RATE)
    assert not c[52:98].any() and c[:48].all()


def test_standing_is_both_feet_still_for_half_a_second():
    T = 300
    still = np.zeros((T, 3))
    moving = still.copy()
    moving[150:, 0] = np.arange(150) * 2 * CONTACT_SPEED / RATE  # from 1.5 s at twice the still speed
    tracks = {"l": (still, still + [0.1, 0, 0], 1.0), "r": (moving, moving + [0.1, 0, 0], 1.0)}
    m = standing(tracks, RATE)
    assert m[:124].all() and not m[126:].any()  # 0.25 s before the foot moves, no longer standing


def _captures():
    """Every capture imitlab is tested on that has standing frames: the CMU trials (../shared), the real
    BVH files of tests/data (PyMO's walk has none: the feet are never both still for 0.5 s)."""
    from imitlab.paths import shared_dir

    cmu = shared_dir() / "mocap" / "cmu"
    sk = read_asf(cmu / "02_template.asf")
    out = {f"{t}.amc": read_amc(cmu / f"{t}.amc", sk) for t in ("13_29", "13_30", "14_14")}
    out["13_29.bvh"] = read_bvh(cmu / "13_29.bvh")
    out.update({p.name: read_bvh(p) for p in sorted(DATA.glob("*.bvh"))})
    return out


@pytest.mark.shared
def test_the_slow_contact_height_is_the_noise_of_standing_feet(shared):
    """CONTACT_HEIGHT_SLOW is the mean plus 4 standard deviations of both feet's heights over the
    standing frames of every capture (docs/mocap.md, "Contacts"); run with -s for the table."""
    pooled = []
    for name, clip in _captures().items():
        h = standing_heights(clip)
        pooled.append(h)
        if len(h):
            print(f"{name:20s} {len(h):6d} foot-frames: mean {h.mean():.4f} sd {h.std():.4f} max {h.max():.4f}")
        else:
            print(f"{name:20s} no standing frames")
    h = np.concatenate(pooled)
    bound = h.mean() + STANDING_NOISE_SD * h.std()
    print(f"pooled {len(h)}: mean {h.mean():.4f} sd {h.std():.4f} -> {bound:.4f}; above it {np.mean(h > bound):.2%}")
    assert abs(CONTACT_HEIGHT_SLOW - bound) < 0.0006, bound
    assert np.mean(h > CONTACT_HEIGHT_SLOW) < 0.005  # a standing foot is read as lifted in fewer than 1 in 200


def test_a_walk_on_a_floor_that_is_not_level_has_no_flight():
    """PyMO's walk climbs 5% of a leg over 7.7 legs: by the height alone, one floor level reads 39% of
    its frames as flight; the floor under each foot reads none."""
    clip = read_bvh(DATA / "pymo_walk.bvh")
    tracks = foot_tracks(clip, person_frame(clip).world)
    cs = {s: foot_contact(a, t, leg, clip.rate_hz, slow_height=CONTACT_HEIGHT)[1] for s, (a, t, leg) in tracks.items()}
    assert np.mean(~(cs["l"] | cs["r"])) < 0.01
    low = {s: np.minimum(a[:, 2], t[:, 2]) / leg for s, (a, t, leg) in tracks.items()}
    level = {s: (v - np.percentile(v, 2.0)) < CONTACT_HEIGHT for s, v in low.items()}
    assert np.mean(~(level["l"] | level["r"])) > 0.3
