"""imitlab: imitation learning of humanoid motion by motion knowledge learning and reuse.

A reproduction of Okuzawa, Kato, Kanoh and Ito, *Imitative Motion Generation for Humanoid Robots
based on the Motion Knowledge Learning and Reuse*, on the Kondo KHR-2HV.  The modules follow the
paper's Fig. 2:

======================  =================================================================
``imitlab.elements``    motion elements and quantisation (eq. 1, 7, 11)
``imitlab.symbols``     motion symbols: left-to-right HMMs, Baum-Welch, Viterbi (eq. 2, 8, 10)
``imitlab.dmp``         rhythmic dynamical movement primitives (eq. 3-6, 12-14)
``imitlab.knowledge``   the motion knowledge DB_K and the modifying DB_M (eq. 9, 15)
``imitlab.imitator``    recognise, learn or modify, per joint (Fig. 2, eq. 7-16): the decision rule
``imitlab.config``      every parameter, once (``ImitatorConfig``)
``imitlab.paper``       the paper's settings and published numbers
``imitlab.experiments`` Table II, Fig. 7, Table III and beyond; verified reuse
``imitlab.retarget``    a human skeleton onto the 17 joints (beyond the paper)
``imitlab.human``       a human as the instructor: reuse across people (beyond the paper)
======================  =================================================================

plus ``robot``, ``sim`` and ``balance`` (MuJoCo; mink), ``motion`` and ``io`` (CSV, Kondo RCB-3, CMU
ASF/AMC/BVH), and ``viz`` (meshcat, widgets, plots).  ``import imitlab`` opens no file; modules are
imported on first use.
"""

from __future__ import annotations

import importlib
import os

# imitlab computes with many small arrays (a 300 × 282 by 282 × 17 product is its largest).  On them
# OpenBLAS's worker threads only cost: on a busy two-core machine such a product takes 16 ms with
# them and 0.24 ms without (docs/developer.md, "Performance").  So one BLAS thread, unless the
# environment says otherwise; it takes effect only if numpy is not imported yet.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .joints import JOINT_NAMES  # noqa: E402

__version__ = "0.1.0"

# Imported on first use, so ``import imitlab`` is quick and opens no model or data file.
_LAZY = {
    "JOINT_LIMITS_DEG": ("imitlab.joints", "JOINT_LIMITS_DEG"),
    "ImitatorConfig": ("imitlab.config", "ImitatorConfig"),
    "Motion": ("imitlab.motion", "Motion"),
    "load_motion": ("imitlab.motion", "load_motion"),
    "MotionFormatError": ("imitlab.motion", "MotionFormatError"),
    "load_gymnastics": ("imitlab.gymnastics", "load_gymnastics"),
    "Imitator": ("imitlab.imitator", "Imitator"),
    "ImitationResult": ("imitlab.imitator", "ImitationResult"),
}

__all__ = ["JOINT_NAMES", "__version__", *_LAZY]


def __getattr__(name):
    if name in _LAZY:
        mod, attr = _LAZY[name]
        return getattr(importlib.import_module(mod), attr)
    raise AttributeError(f"module 'imitlab' has no attribute {name!r}")
