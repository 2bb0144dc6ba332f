"""ASF/AMC and BVH readers: conventions checked on CMU 13_29 read both ways, and bad files."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from imitlab.cli import main
from imitlab.io.mocap import (
    CMU_ASF_TO_BVH,
    MocapFormatError,
    euler_matrices,
    label_segments,
    read_amc,
    read_asf,
    read_bvh,
    read_labels,
)

# -- a tiny skeleton, written here, for the error cases ----------------------------------------
ASF = """:version 1.10
:name tiny
:units
  mass 1.0
  length 0.45
  angle deg
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name lfemur
     direction 0 -1 0
     length 2.0
     axis 0 0 20  XYZ
    dof rx ry rz
  end
  begin
     id 2
     name ltibia
     direction 0 -1 0
     length 1.5
     axis 0 0 20  XYZ
    dof rx
  end
:hierarchy
  begin
    root lfemur
    lfemur ltibia
  end
"""
AMC = """:FULLY-SPECIFIED
:DEGREES
1
root 0 10 0 0 0 0
lfemur 10 0 0
ltibia 30
2
root 0 10 0 0 0 0
lfemur 20 0 0
ltibia 40
"""
BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Yrotation Xrotation
  JOINT Leg
  {
    OFFSET 0 -2 0
    CHANNELS 3 Zrotation Yrotation Xrotation
    End Site
    {
      OFFSET 0 -1.5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0083333
0 10 0 0 0 0 0 0 30
0 10 0 0 0 0 0 0 40
"""


@pytest.fixture
def tiny(tmp_path):
    (tmp_path / "t.asf").write_text(ASF)
    (tmp_path / "t.amc").write_text(AMC)
    (tmp_path / "t.bvh").write_text(BVH)
    return tmp_path


def test_euler_matrices_equal_scipy():
    a = np.random.default_rng(0).uniform(-180, 180, (40, 3))
    for axes in ("XYZ", "ZYX", "xyz", "zyx", "YXZ"):
        ref = Rotation.from_euler(axes, a, degrees=True).as_matrix()
        assert np.allclose(euler_matrices(axes, a, intrinsic=axes.isupper()), ref, atol=1e-12), axes


def test_tiny_amc_forward_kinematics(tiny):
    clip = read_amc(tiny / "t.amc", tiny / "t.asf")
    assert clip.n_frames == 2 and clip.rate_hz == 120.0
    i, j = clip.index("lfemur"), clip.index("ltibia")
    # a bone starts at its parent's end and keeps its length
    assert np.allclose(clip.starts[:, j], clip.ends[:, i])
    assert np.allclose(np.linalg.norm(clip.ends[:, j] - clip.starts[:, j], axis=1), 1.5)
    # L = C M C^-1: the knee rotates about the femur's own x axis, which C turns by 20 deg about z
    C = Rotation.from_euler("xyz", [0, 0, 20], degrees=True).as_matrix()
    M = Rotation.from_euler("x", 30, degrees=True).as_matrix()
    assert np.allclose(clip.local[0, j], C @ M @ C.T)
    axis = C @ np.array([1.0, 0, 0])
    assert np.allclose(clip.local[0, j] @ axis, axis)  # the rotation axis is C x
    assert abs(clip.unit_m - 0.0254 / 0.45) < 1e-12


def test_tiny_bvh_is_intrinsic(tiny):
    clip = read_bvh(tiny / "t.bvh")
    assert clip.rate_hz == 120.0 and clip.bones == ("Hips", "Leg")
    assert np.allclose(clip.local[1, 1], Rotation.from_euler("ZYX", [0, 0, 40], degrees=True).as_matrix())
    assert np.allclose(clip.starts[:, 1], [[0, 8, 0]] * 2)  # root at y = 10, leg offset -2
    assert np.allclose(clip.lengths, [2.0, 1.5])


BAD_AMC = {
    "truncated": (AMC.rsplit("\n", 2)[0] + "\n", "lacks bones ['ltibia']", 9),
    "unknown bone": (AMC.replace("ltibia 40", "lknee 40"), "unknown bone 'lknee'", 10),
    "wrong dof count": (AMC.replace("lfemur 20 0 0", "lfemur 20 0"), "has 3 DOF", 9),
    "non-numeric": (AMC.replace("ltibia 30", "ltibia 3O"), "'3O' is not a number", 6),
}


@pytest.mark.parametrize("case", BAD_AMC)
def test_bad_amc_names_file_and_line(tiny, case, capsys):
    text, what, line = BAD_AMC[case]
    (tiny / "bad.amc").write_text(text)
    with pytest.raises(MocapFormatError) as exc:
        read_amc(tiny / "bad.amc", tiny / "t.asf")
    msg = str(exc.value)
    assert "bad.amc" in msg and f"line {line}" in msg and what in msg, msg
    assert main(["import-mocap", str(tiny / "bad.amc"), "--asf", str(tiny / "t.asf"), "--out",
                 str(tiny / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.amc" in err and f"line {line}" in err and what in err
    assert not (tiny / "o.csv").exists()


BAD_BVH = {
    "no MOTION": (BVH.split("MOTION")[0], "no MOTION section"),
    "truncated frames": (BVH.rsplit("\n", 2)[0] + "\n", "Frames: says 2 but the file has 1"),
    "wrong channel count": (BVH.replace("0 10 0 0 0 0 0 0 40", "0 10 0 0 0 0 0 40"), "has 8 values"),
    "non-numeric": (BVH.replace("0 10 0 0 0 0 0 0 40", "0 10 0 0 0 x 0 0 40"), "'x' is not a number"),
    "unbalanced": (BVH.replace("  }\n}\nMOTION", "  }\nMOTION"), "braces are not closed"),
}


@pytest.mark.parametrize("case", BAD_BVH)
def test_bad_bvh_names_file_and_line(tiny, case, capsys):
    text, what = BAD_BVH[case]
    (tiny / "bad.bvh").write_text(text)
    with pytest.raises(MocapFormatError) as exc:
        read_bvh(tiny / "bad.bvh")
    msg = str(exc.value)
    assert "bad.bvh" in msg and "line " in msg and what in msg, msg
    assert main(["import-mocap", str(tiny / "bad.bvh"), "--out", str(tiny / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "bad.bvh" in err and what in err


def test_bad_asf_and_cli_options(tiny, capsys):
    (tiny / "bad.asf").write_text(ASF.replace("    lfemur ltibia\n", "    lfemur lshin\n"))
    with pytest.raises(MocapFormatError, match=r"bad\.asf, line \d+: unknown bone 'lshin'"):
        read_asf(tiny / "bad.asf")
    assert main(["import-mocap", str(tiny / "t.amc")]) == 2  # no --asf
    assert "--asf" in capsys.readouterr().err
    assert main(["import-mocap", str(tiny / "t.bvh"), "--labels", "x.txt", "--segment", "Dance"]) == 2
    assert "--segment must be one of" in capsys.readouterr().err


def test_labels(tmp_path):
    (tmp_path / "l.txt").write_text("1 1 1 2 2\n3\n")
    segs = label_segments(read_labels(tmp_path / "l.txt"))
    assert [(s["name"], s["t0"], s["t1"]) for s in segs] == [("JumpJack", 0.0, 0.3), ("Jog", 0.3, 0.5),
                                                            ("Squat", 0.5, 0.6)]
    (tmp_path / "m.txt").write_text("1 1\n1 99\n")
    with pytest.raises(MocapFormatError, match=r"m\.txt, line 2: unknown label 99"):
        read_labels(tmp_path / "m.txt")


# -- CMU 13_29, both ways ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def both(shared):
    d = shared / "mocap" / "cmu"
    return read_amc(d / "13_29.amc", d / "02_template.asf"), read_bvh(d / "13_29.bvh"), d


def _direction_errors(amc, bvh):
    """Per bone: angle (deg) between L·d of the AMC and of the BVH, every frame (BVH frame 0 is a T-pose)."""
    out = {}
    for asf_bone, bvh_joint in CMU_ASF_TO_BVH.items():
        i, j = amc.index(asf_bone), bvh.index(bvh_joint)
        d = amc.directions[i] if i else np.array([0.0, 1.0, 0.0])  # the root has no length: its up axis
        a = amc.local[:, i] @ d
        b = bvh.local[1:, j] @ d
        out[asf_bone] = np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.sum(a * b, axis=1)))
    return out


@pytest.mark.shared
def test_amc_through_asf_equals_bvh_on_every_frame(both):
    amc, bvh, _ = both
    assert amc.n_frames == 4592 and bvh.n_frames == 4593 and bvh.rate_hz == 120.0
    errs = _direction_errors(amc, bvh)
    assert len(errs) == 31
    worst = max(e.max() for e in errs.values())
    assert worst < 0.01, {k: float(e.max()) for k, e in errs.items() if e.max() >= 0.01}
    # where the BVH keeps a bone's length, its rest direction is the ASF's (up to subject 13's build)
    for asf_bone in ("lfemur", "ltibia", "lhumerus", "lradius", "rfemur", "rhumerus"):
        i, j = amc.index(asf_bone), bvh.index(CMU_ASF_TO_BVH[asf_bone])
        assert np.degrees(np.arccos(np.clip(amc.directions[i] @ bvh.directions[j], -1, 1))) < 0.01


@pytest.mark.shared
def test_extrinsic_bvh_reading_is_measurably_wrong(both):
    amc, _, d = both
    wrong = read_bvh(d / "13_29.bvh", euler="extrinsic")
    errs = _direction_errors(amc, wrong)
    rms = float(np.sqrt(np.mean(np.concatenate([e for e in errs.values()]) ** 2)))
    assert rms > 10.0  # measured 22.5 deg RMS (docs/mocap.md)


# -- a BVH writer for the tests: re-export a motion under other names, channel orders and End Sites --
def bvh_skeleton(clip):
    """The hierarchy of a clip read from a BVH: names, parents, offsets (from frame 0) and End Sites."""
    B = len(clip.bones)
    offsets = np.zeros((B, 3))
    for i, p in enumerate(clip.parents):
        if p >= 0:
            offsets[i] = clip.rotations[0, p].T @ (clip.starts[0, i] - clip.starts[0, p])
    children = {p for p in clip.parents if p >= 0}
    ends = {i: clip.lengths[i] * clip.directions[i] for i in range(B) if i not in children}
    return {"names": list(clip.bones), "parents": list(clip.parents), "offsets": offsets, "end_sites": ends}


def write_bvh(path, sk, local, root_pos, rate_hz, *, names=None, orders="ZYX", root_order=None, zero_end_sites=(),
              position_channels_last=False, newline="\n"):
    """Write a BVH: ``local`` (T, B, 3, 3) rotations, ``root_pos`` (T, 3).

    ``names`` renames the joints (a dict or a function); ``orders`` gives each joint's rotation
    channel order (one string, or a dict by original name); ``zero_end_sites`` lists joints whose End
    Site gets a zero offset (the bone then takes no length from it).
    """
    B = len(sk["names"])
    rename = (names if callable(names) else (lambda n: (names or {}).get(n, n)))
    order = [orders.get(n, "ZYX") if isinstance(orders, dict) else orders for n in sk["names"]]
    if root_order:
        order[0] = root_order
    kids = {i: [j for j in range(B) if sk["parents"][j] == i] for i in range(B)}
    lines = ["HIERARCHY"]

    def emit(i, depth):
        ind = "\t" * depth
        lines.append(f"{ind}{'ROOT' if depth == 0 else 'JOINT'} {rename(sk['names'][i])}")
        lines.append(f"{ind}{{")
        o = sk["offsets"][i]
        lines.append(f"{ind}\tOFFSET {o[0]:.6f} {o[1]:.6f} {o[2]:.6f}")
        rot = [f"{a}rotation" for a in order[i]]
        if depth == 0:
            pos = ["Xposition", "Yposition", "Zposition"]
            chs = rot + pos if position_channels_last else pos + rot
        else:
            chs = rot
        lines.append(f"{ind}\tCHANNELS {len(chs)} {' '.join(chs)}")
        for j in kids[i]:
            emit(j, depth + 1)
        if i in sk["end_sites"]:
            e = np.zeros(3) if sk["names"][i] in zero_end_sites else sk["end_sites"][i]
            lines.extend([f"{ind}\tEnd Site", f"{ind}\t{{", f"{ind}\t\tOFFSET {e[0]:.6f} {e[1]:.6f} {e[2]:.6f}",
                      f"{ind}\t}}"])
        lines.append(f"{ind}}}")

    emit(0, 0)
    T = len(local)
    lines += ["MOTION", f"Frames: {T}", f"Frame Time: {1.0 / rate_hz:.7f}"]
    cols = []
    for i in range(B):
        ang = Rotation.from_matrix(local[:, i]).as_euler(order[i].upper(), degrees=True)  # intrinsic
        if i == 0:
            cols += [ang, root_pos] if position_channels_last else [root_pos, ang]
        else:
            cols.append(ang)
    data = np.hstack(cols)
    lines += [" ".join(f"{v:.6f}" for v in row) for row in data]
    Path(path).write_text(newline.join(lines) + newline, encoding="utf-8", newline="")
    return Path(path)
