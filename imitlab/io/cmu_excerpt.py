"""The excerpt of the CMU trials that ships with imitlab (``data/mocap/cmu``), and how it is made.

A learner's clone has no ``../shared``.  So that notebook 10 and ``python -m imitlab human`` run
there, imitlab carries the labelled segments the course uses (the rhythmic exercises of trials
13_29, 13_30 and 14_14) and nothing else: the bones the retargeting reads and their ancestors (no
hands, fingers or toes), every second frame (60 Hz), angles to 0.1°, with half a second of the trial on
either side of each segment.  The files are ordinary ASF/AMC,
read by :func:`imitlab.io.mocap.read_amc`; each AMC's comment lines say where the segment lies in
its trial and at what rate it is sampled (AMC files do not store a rate).

The CMU Graphics Lab Motion Capture Database allows its data inside a product, not the resale of
the data itself.  Credit: "The data used in this project was obtained from mocap.cs.cmu.edu. The
database was created with funding from NSF EIA-0196217."
"""

from __future__ import annotations

import re
from pathlib import Path

from .mocap import LABEL_NAMES, MocapClip, MocapFormatError, label_segments, read_amc, read_asf, read_labels

__all__ = ["EXCERPT_BONES", "SEGMENTS", "SKELETON", "excerpt_dir", "write_excerpt", "read_segment", "segment_files"]

#: The bones kept: what :func:`imitlab.retarget.retarget` reads (CMU_ROLES) and their ancestors.
EXCERPT_BONES = ("root", "lowerback", "upperback", "thorax", "lowerneck", "upperneck", "head",
                 "lclavicle", "lhumerus", "lradius", "rclavicle", "rhumerus", "rradius",
                 "lhipjoint", "lfemur", "ltibia", "lfoot", "rhipjoint", "rfemur", "rtibia", "rfoot")
#: The skeleton file of the excerpt (the kept bones of CMU's 02 skeleton).
SKELETON = "skeleton.asf"
_HEADER = re.compile(r"#\s*imitlab-excerpt\s+(.*)")


def excerpt_dir() -> Path:
    """The shipped excerpt: the checkout's ``data/mocap/cmu``, else the installed package's copy."""
    from ..paths import PACKAGE_DIR, REPO_ROOT

    for c in (REPO_ROOT / "data" / "mocap" / "cmu", PACKAGE_DIR / "data" / "mocap" / "cmu"):
        if c.is_dir():
            return c
    return REPO_ROOT / "data" / "mocap" / "cmu"


def _trim_asf(text: str, keep) -> str:
    """The ASF text with only the bones in ``keep`` (bonedata blocks and hierarchy lines)."""
    out, block, in_bones, in_hier = [], [], False, False
    for line in text.splitlines():
        s = line.strip()
        if s.startswith(":"):
            in_bones, in_hier = s == ":bonedata", s == ":hierarchy"
            out.append(line)
            continue
        if in_bones:
            block.append(line)
            if s == "end":
                name = next(b.split()[1] for b in block if b.strip().startswith("name "))
                if name in keep:
                    out.extend(block)
                block = []
            continue
        if in_hier and s not in ("begin", "end"):
            parent, *children = s.split()
            children = [c for c in children if c in keep]
            if parent in keep and children:
                out.append("    " + " ".join([parent, *children]))
            continue
        out.append(line)
    return "\n".join(out) + "\n"


def _fmt(v: float) -> str:
    s = f"{v:.1f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


#: The segments the course uses: the two people's exercises of ``imitlab.human`` (TEACHER, STUDENT) and
#: 13_30's jumping jacks, which notebook 10 shows being refused (1.8 s, too short).
SEGMENTS = ("JumpJack_13_29", "KneeRaise_13_29", "Squat_13_29", "Jog_13_30", "JumpJack_13_30",
            "JumpJack_14_14", "KneeRaise_14_14", "Squat_14_14", "Jog_14_14")


def write_excerpt(src, out, *, segments=SEGMENTS, asf: str = "02_template.asf", step: int = 2,
                  capture_hz: float = 120.0, margin_s: float = 0.5) -> list[Path]:
    """Write the excerpt from the full trials in ``src`` to ``out``: ``skeleton.asf`` and one
    ``<Exercise>_<trial>.amc`` per labelled segment named in ``segments``, every ``step``-th frame,
    with ``margin_s`` of the trial on either side (so that the retargeting's zero-phase filter
    starts and ends outside the segment, as it does on the whole trial)."""
    trials = sorted({s.rsplit("_", 2)[-2] + "_" + s.rsplit("_", 1)[-1] for s in segments})
    src, out = Path(src), Path(out)
    out.mkdir(parents=True, exist_ok=True)
    (out / SKELETON).write_text(_trim_asf((src / asf).read_text(encoding="utf-8"), set(EXCERPT_BONES)),
                                encoding="utf-8")
    written = [out / SKELETON]
    for tr in trials:
        lines = (src / f"{tr}.amc").read_text(encoding="utf-8").splitlines()
        frames, cur = [], None
        for raw in lines:
            s = raw.strip()
            if not s or s.startswith(("#", ":")):
                continue
            if s.isdigit():
                cur = []
                frames.append(cur)
            elif cur is not None:
                name, *vals = s.split()
                if name in EXCERPT_BONES:
                    cur.append(" ".join([name, *(_fmt(float(v)) for v in vals)]))
        for seg in label_segments(read_labels(src / f"{tr}_labels10fps.txt")):
            if f"{seg['name']}_{tr}" not in segments:
                continue
            a = max(0, int(round((seg["t0"] - margin_s) * capture_hz)))
            b = min(int(round((seg["t1"] + margin_s) * capture_hz)), len(frames))
            keep = frames[a:b:step]
            rate = capture_hz / step
            head = [f"# imitlab-excerpt trial={tr} exercise={seg['name']} t0={a / capture_hz:g} rate_hz={rate:g} "
                    f"segment={seg['t0']:g},{min(seg['t1'], (len(frames) - 1) / capture_hz):g}",
                    f"# CMU trial {tr}, {seg['name']} from {a / capture_hz:.2f} s, every {step}th frame of "
                    f"{capture_hz:g} Hz, bones {len(EXCERPT_BONES)} of the skeleton, 0.1 deg.",
                    "# The data used in this project was obtained from mocap.cs.cmu.edu. The database was "
                    "created with funding from NSF EIA-0196217.",
                    ":FULLY-SPECIFIED", ":DEGREES"]
            body = [f"{k}\n" + "\n".join(f) for k, f in enumerate(keep, start=1)]
            path = out / f"{seg['name']}_{tr}.amc"
            path.write_text("\n".join(head + body) + "\n", encoding="utf-8")
            written.append(path)
    return written


def segment_files(folder=None) -> list[Path]:
    """The excerpt's segment files, sorted."""
    d = Path(folder) if folder is not None else excerpt_dir()
    return sorted(p for p in d.glob("*.amc"))


def read_segment(path, skeleton=None) -> tuple[MocapClip, dict]:
    """One segment of the excerpt: the clip (at its own rate) and ``{trial, exercise, t0, rate_hz,
    segment}``: ``t0`` is where the clip starts in its trial, ``segment`` the labelled (t0, t1) in
    the trial (s); the clip holds a margin of the trial on either side.

    Raises
    ------
    MocapFormatError
        If the file lacks the ``# imitlab-excerpt`` line, naming the file.
    """
    path = Path(path)
    meta = None
    with path.open(encoding="utf-8") as f:
        for line in f:
            m = _HEADER.match(line.strip())
            if m:
                meta = dict(kv.split("=", 1) for kv in m.group(1).split())
                break
            if not line.startswith("#"):
                break
    if meta is None or not {"trial", "exercise", "t0", "rate_hz", "segment"} <= set(meta):
        raise MocapFormatError("not an imitlab excerpt: no '# imitlab-excerpt trial=… exercise=… t0=… rate_hz=… "
                               "segment=…' line before the frames", source=path)
    if meta["exercise"] not in LABEL_NAMES.values():
        raise MocapFormatError(f"unknown exercise {meta['exercise']!r}", source=path)
    sk = skeleton if skeleton is not None else read_asf(path.parent / SKELETON)
    try:
        seg = tuple(float(x) for x in meta["segment"].split(","))
        info = {"trial": meta["trial"], "exercise": meta["exercise"], "t0": float(meta["t0"]),
                "rate_hz": float(meta["rate_hz"]), "segment": seg}
    except ValueError:
        raise MocapFormatError(f"bad numbers in the excerpt line: {meta}", source=path) from None
    if len(seg) != 2 or not seg[0] < seg[1] or not info["rate_hz"] > 0:
        raise MocapFormatError(f"bad segment or rate in the excerpt line: {meta}", source=path)
    clip = read_amc(path, sk, rate_hz=info["rate_hz"], name=f"{meta['exercise']}_{meta['trial']}")
    return clip, info
