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
    "truncated frames": (BVH.rsplit("\n", 2)[0] + "\n", "Frames: says 2 (line 17) but the file has 1"),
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
              position_channels_last=False, root_positions=True, newline="\n", digits=6):
    """Write a BVH: ``local`` (T, B, 3, 3) rotations, ``root_pos`` (T, 3).

    ``names`` renames the joints (a dict or a function); ``orders`` gives each joint's rotation
    channel order (one string, or a dict by original name); ``zero_end_sites`` lists joints whose End
    Site gets a zero offset (the bone then takes no length from it); ``root_positions=False`` gives
    the root rotation channels only.
    """
    B = len(sk["names"])
    rename = (names if callable(names) else (lambda n: (names or {}).get(n, n)))
    order = [orders.get(n, "ZYX") if isinstance(orders, dict) else orders for n in sk["names"]]
    if root_order:
        order[0] = root_order
    kids = {i: [j for j in range(B) if sk["parents"][j] == i] for i in range(B)}
    lines = ["HIERARCHY"]
    dfs = []  # the file's joint order: the channels of each frame follow it

    def emit(i, depth):
        dfs.append(i)
        ind = "\t" * depth
        lines.append(f"{ind}{'ROOT' if depth == 0 else 'JOINT'} {rename(sk['names'][i])}")
        lines.append(f"{ind}{{")
        o = sk["offsets"][i]
        lines.append(f"{ind}\tOFFSET {o[0]:.{digits}f} {o[1]:.{digits}f} {o[2]:.{digits}f}")
        rot = [f"{a}rotation" for a in order[i]]
        if depth == 0 and root_positions:
            pos = ["Xposition", "Yposition", "Zposition"]
            chs = rot + pos if position_channels_last else pos + rot
        else:
            chs = rot
        lines.append(f"{ind}\tCHANNELS {len(chs)} {' '.join(chs)}")
        for j in kids[i]:
            emit(j, depth + 1)
        if i in sk["end_sites"]:
            e = np.zeros(3) if sk["names"][i] in zero_end_sites else sk["end_sites"][i]
            off = " ".join(f"{x:.{digits}f}" for x in e)
            lines.extend([f"{ind}\tEnd Site", f"{ind}\t{{", f"{ind}\t\tOFFSET {off}", f"{ind}\t}}"])
        lines.append(f"{ind}}}")

    emit(0, 0)
    T = len(local)
    lines += ["MOTION", f"Frames: {T}", f"Frame Time: {1.0 / rate_hz:.7f}"]
    cols = []
    for i in dfs:
        ang = Rotation.from_matrix(local[:, i]).as_euler(order[i].upper(), degrees=True)  # intrinsic
        if i == 0 and root_positions:
            cols += [ang, root_pos] if position_channels_last else [root_pos, ang]
        else:
            cols.append(ang)
    data = np.hstack(cols)
    lines += [" ".join(f"{v:.{digits}f}" for v in row) for row in data]
    Path(path).write_text(newline.join(lines) + newline, encoding="utf-8", newline="")
    return Path(path)


# -- a synthetic person on the CMU BVH skeleton's joint names (y up, facing +z, left = +x) -----------
_SYNTH = [("Hips", None, (0, 0, 0)),
          ("Spine", "Hips", (0, 2, 0)), ("Spine1", "Spine", (0, 3, 0)), ("Neck", "Spine1", (0, 3, 0)),
          ("Head", "Neck", (0, 1.5, 0))]
for _s, _x in (("Left", 1.0), ("Right", -1.0)):
    _SYNTH += [(f"{_s}UpLeg", "Hips", (1.5 * _x, -1, 0)), (f"{_s}Leg", f"{_s}UpLeg", (0, -7, 0)),
               (f"{_s}Foot", f"{_s}Leg", (0, -7, 0)), (f"{_s}ToeBase", f"{_s}Foot", (0, -0.5, 2)),
               (f"{_s}Shoulder", "Spine1", (1 * _x, 2.5, 0)), (f"{_s}Arm", f"{_s}Shoulder", (2 * _x, 0, 0)),
               (f"{_s}ForeArm", f"{_s}Arm", (5 * _x, 0, 0)), (f"{_s}Hand", f"{_s}ForeArm", (4.5 * _x, 0, 0))]
_SYNTH_ENDS = {"Head": (0, 2, 0), "LeftToeBase": (0, 0, 1), "RightToeBase": (0, 0, 1), "LeftHand": (1.5, 0, 0),
               "RightHand": (-1.5, 0, 0)}


def synth_skeleton():
    """A stick person named like CMU's BVH conversions, for write_bvh (T-pose at rest)."""
    names = [n for n, _, _ in _SYNTH]
    return {"names": names, "parents": [-1 if p is None else names.index(p) for _, p, _ in _SYNTH],
            "offsets": np.array([o for _, _, o in _SYNTH], float),
            "end_sites": {names.index(n): np.array(e, float) for n, e in _SYNTH_ENDS.items()}}


def synth_motion(seconds=3.0, rate=120.0, period=1.5):
    """Local rotations (T, B, 3, 3) and root positions of a jumping-jack-like exercise: the arms rise
    sideways from down to up and the elbows bend, the thighs rise forward alternately, the knees bend."""
    from imitlab.retarget import axis_rotation

    sk = synth_skeleton()
    names = sk["names"]
    T = int(round(seconds * rate))
    t = np.arange(T) / rate
    w = 2 * np.pi * t / period
    L = np.tile(np.eye(3), (T, len(names), 1, 1))
    for s, sg in (("Left", 1.0), ("Right", -1.0)):
        arm = np.radians(-75 + 80 * (1 - np.cos(w)))  # from down (−75° from the T-pose) to above
        L[:, names.index(f"{s}Arm")] = axis_rotation("z", sg * arm) @ axis_rotation("x", np.radians(10 * np.sin(w)))
        L[:, names.index(f"{s}ForeArm")] = axis_rotation("y", -sg * np.radians(20 + 15 * np.sin(w)))
        ph = 0.0 if s == "Left" else np.pi
        L[:, names.index(f"{s}UpLeg")] = axis_rotation("x", -np.radians(30 * (1 - np.cos(w + ph))))
        L[:, names.index(f"{s}Leg")] = axis_rotation("x", np.radians(5 + 35 * (1 - np.cos(w + ph))))
        L[:, names.index(f"{s}Foot")] = axis_rotation("x", -np.radians(10 * np.sin(w + ph)))
    L[:, 0] = axis_rotation("y", np.radians(5 * np.sin(w))) @ axis_rotation("x", np.radians(3 * np.sin(w)))
    root = np.column_stack([np.zeros(T), 15 + 0.3 * np.sin(w), np.zeros(T)])
    return L, root


def synth_bvh(path, seconds=3.0, rate=120.0, **kw):
    L, root = synth_motion(seconds, rate)
    return write_bvh(path, synth_skeleton(), L, root, rate, **kw)


def test_synthetic_bvh_reads_and_retargets(tmp_path):
    from imitlab import JOINT_NAMES
    from imitlab.retarget import retarget

    clip = read_bvh(synth_bvh(tmp_path / "s.bvh"))
    assert clip.n_frames == 360 and clip.rate_hz == 120.0
    L, _ = synth_motion()
    order = [clip.index(n) for n in synth_skeleton()["names"]]
    assert np.allclose(clip.local[:, order], L, atol=1e-5)  # the writer and the reader agree (6 decimals)
    r = retarget(clip)
    roll = r.q[:, JOINT_NAMES.index("l_shoulder_roll")]
    assert np.ptp(roll) > 120 and r.report["bent_against"]["l_knee"] == 0.0


# -- any BVH skeleton, through skeleton maps ------------------------------------------------------
def _mixamo_name(n):
    """CMU's BVH joint names as Mixamo's (mixamorig:Spine2 is CMU's Spine1), in odd capitalisation."""
    n = {"LowerBack": "Spine", "Spine": "Spine1", "Spine1": "Spine2"}.get(n, n)
    return "MixamoRig:" + (n.lower() if "Left" in n else n)


_COMMON = {"Spine1": "Chest", "Spine": "Abdomen", "LowerBack": "Waist"}
for _s in ("Left", "Right"):
    _COMMON.update({f"{_s}Shoulder": f"{_s}Collar", f"{_s}Arm": f"{_s}Shoulder", f"{_s}ForeArm": f"{_s}Elbow",
                    f"{_s}Hand": f"{_s}Wrist", f"{_s}UpLeg": f"{_s}Hip", f"{_s}Leg": f"{_s}Knee",
                    f"{_s}Foot": f"{_s}Ankle", f"{_s}ToeBase": f"{_s}Toe"})


def _variants(tmp_path, sk, L, root, rate):
    """The same motion as a CMU-named BVH, a Mixamo BVH (ZXY, positions last) and a Hips/Chest/
    LeftShoulder-style BVH (YXZ, a rotation-only root); End Sites zero in the last two."""
    leaves = [sk["names"][i] for i in sk["end_sites"]]
    return {
        "cmu_bvh": write_bvh(tmp_path / "cmu.bvh", sk, L, root, rate),
        "mixamo": write_bvh(tmp_path / "mixamo.bvh", sk, L, root, rate, names=_mixamo_name, orders="ZXY",
                            position_channels_last=True, zero_end_sites=leaves),
        "common": write_bvh(tmp_path / "common.bvh", sk, L, root, rate, names=_COMMON, orders="YXZ",
                            root_order="ZXY", root_positions=False, zero_end_sites=leaves),
    }


def _agree_with_cmu(files):
    from imitlab.retarget import retarget

    out = {}
    ref = retarget(read_bvh(files["cmu_bvh"]))
    for kind, f in files.items():
        clip = read_bvh(f)
        assert clip.skeleton_map == kind, (kind, clip.skeleton_map)
        r = retarget(clip)
        out[kind] = float(np.abs(r.q - ref.q).max())
    return out


def test_mixamo_and_common_skeletons_import_like_cmu(tmp_path, capsys):
    L, root = synth_motion(seconds=3.0)
    files = _variants(tmp_path, synth_skeleton(), L, root, 120.0)
    assert "CHANNELS 3 Zrotation Xrotation Yrotation" in files["mixamo"].read_text()
    assert "ROOT Hips\n{\n\tOFFSET 0.000000 0.000000 0.000000\n\tCHANNELS 3 Zrotation Xrotation Yrotation" in \
        files["common"].read_text()
    dev = _agree_with_cmu(files)
    assert max(dev.values()) < 3.0, dev  # measured: 1e-4 deg (6 decimals in the files)
    out = tmp_path / "o.csv"
    assert main(["import-mocap", str(files["mixamo"]), "--out", str(out), "--json", "--no-balance"]) == 0
    assert '"skeleton_map": "mixamo"' in capsys.readouterr().out


@pytest.mark.shared
def test_cmu_motion_re_exported_as_mixamo_and_common_agrees_within_3_degrees(shared, tmp_path):
    cmu = read_bvh(shared / "mocap" / "cmu" / "13_29.bvh")
    sk = bvh_skeleton(cmu)
    for t0, t1 in ((0.5, 3.5), (25.0, 28.0)):  # jumping jacks (arms), knee raises (legs)
        sl = slice(int(t0 * 120), int(t1 * 120))
        files = _variants(tmp_path, sk, cmu.local[sl], cmu.starts[sl, 0], 120.0)
        dev = _agree_with_cmu(files)
        assert max(dev.values()) < 3.0, (t0, dev)


def test_missing_roles_are_named_with_the_closest_bones(tmp_path, capsys):
    L, root = synth_motion(seconds=2.0)
    names = {"LeftForeArm": "LeftLowArm", "RightForeArm": "RightLowArm", "Spine1": "Torso"}
    p = write_bvh(tmp_path / "odd.bvh", synth_skeleton(), L, root, 120.0, names=names)
    assert main(["import-mocap", str(p), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "odd.bvh" in err, err
    assert "no bones for the roles l_forearm, r_forearm" in err  # the chest: Torso, where both arms hang
    assert "l_forearm ~ LeftLowArm" in err and "--skeleton-map" in err, err
    # a map of one's own names them
    import json

    mp = tmp_path / "odd.json"
    bones = dict(json.loads((Path(__import__("imitlab.io.mocap").io.mocap.__file__).parent / "skeleton-maps" /
                             "cmu_bvh.json").read_text())["bones"])
    bones.update({"LeftLowArm": "l_forearm", "RightLowArm": "r_forearm", "Torso": "chest"})
    mp.write_text(json.dumps({"name": "odd", "bones": bones}))
    assert main(["import-mocap", str(p), "--skeleton-map", str(mp), "--out", str(tmp_path / "o.csv"),
                 "--json", "--no-balance"]) == 0
    assert '"skeleton_map": "odd"' in capsys.readouterr().out
    mp.write_text(json.dumps({"bones": {"Hips": "waist"}}))
    assert main(["import-mocap", str(p), "--skeleton-map", str(mp)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "odd.json" in err and "unknown role 'waist'" in err


def test_a_needed_bone_without_length_is_named(tmp_path, capsys):
    """A forearm that ends in a zero End Site (no hand) has no direction to copy: said so, exit 2."""
    sk = synth_skeleton()
    L, root = synth_motion(seconds=2.0)
    keep = [i for i, n in enumerate(sk["names"]) if not n.endswith("Hand")]
    new = {old: k for k, old in enumerate(keep)}
    sk2 = {"names": [sk["names"][i] for i in keep],
           "parents": [-1 if sk["parents"][i] < 0 else new[sk["parents"][i]] for i in keep],
           "offsets": sk["offsets"][keep],
           "end_sites": {new[i]: e for i, e in sk["end_sites"].items() if i in new}}
    for s in ("Left", "Right"):
        sk2["end_sites"][sk2["names"].index(f"{s}ForeArm")] = np.zeros(3)
    p = write_bvh(tmp_path / "nohands.bvh", sk2, L[:, keep], root, 120.0)
    assert main(["import-mocap", str(p), "--out", str(tmp_path / "o.csv")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nohands.bvh" in err and "'LeftForeArm' (l_forearm) has no length" in err


def test_amc_takes_a_skeleton_map_too(tiny):
    import json

    from imitlab.io.mocap import SkeletonMap, bone_key, choose_roles

    clip = read_amc(tiny / "t.amc", tiny / "t.asf")
    assert clip.skeleton_map == "cmu_asf" and clip.roles == {"pelvis": "root", "l_thigh": "lfemur", "l_shank": "ltibia"}
    (tiny / "m.json").write_text(json.dumps({"name": "mine", "bones": {"ROOT": "pelvis", "L-Femur": "l_shank"}}))
    clip = read_amc(tiny / "t.amc", tiny / "t.asf", skeleton_map=tiny / "m.json")
    assert clip.skeleton_map == "mine" and clip.roles == {"pelvis": "root", "l_shank": "lfemur"}
    assert bone_key("mixamorig1:Left_Fore.Arm") == "leftforearm"
    # Mixamo's prefix puts its map first even where CMU's would also find every role
    names = [f"mixamorig:{n}" for n in synth_skeleton()["names"]] + ["mixamorig:Spine2"]
    assert choose_roles(names)[1] == "mixamo" and choose_roles(names)[0]["chest"] == "mixamorig:Spine2"
    assert choose_roles(synth_skeleton()["names"])[1] == "cmu_bvh"
    with pytest.raises(MocapFormatError, match="nomap.json: skeleton map not found"):
        SkeletonMap.load(tiny / "nomap.json")
    (tiny / "bad.json").write_text("{not json")
    with pytest.raises(MocapFormatError, match="bad.json: not a JSON skeleton map"):
        SkeletonMap.load(tiny / "bad.json")
