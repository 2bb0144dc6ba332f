"""One machine, two kinds of CPU: numpy's dispatch limited to the baseline must decide the same.

numpy sends ``exp``, ``log``, ``sin`` and friends to code for the vector units it finds (AVX-512,
AVX2, NEON …), and OpenBLAS picks a kernel for the CPU; each changes the last bits.  A learner's
laptop or a CI machine has other units than the machine that wrote a test.  So this check runs the
experiments twice in fresh processes, once as the machine is and once with every dispatched feature
above numpy's baseline switched off (``NPY_DISABLE_CPU_FEATURES``) and OpenBLAS on its generic kernel
(``OPENBLAS_CORETYPE``), and asks that Table II, Table III, all 5040 orders and the reuse variants
decide the same and that their errors agree within 1e-9°.  It then runs the precision-sensitive tests
(marker ``precision``) again under the limited dispatch.
"""

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
ERR_TOL_DEG = 1e-9
SCORE_TOL = 1e-9
#: OpenBLAS's generic kernel per architecture (a core type every CPU of that architecture runs)
GENERIC_BLAS = {"x86_64": "Prescott", "AMD64": "Prescott", "aarch64": "ARMV8", "arm64": "ARMV8"}


def limited_env() -> tuple[dict, list]:
    """The environment of a run with numpy's dispatch limited to the baseline, and the features it
    switches off (those above the baseline that this machine has; none where numpy finds none)."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    above = [f for f in __cpu_dispatch__ if __cpu_features__.get(f)]
    already = os.environ.get("NPY_DISABLE_CPU_FEATURES", "").split()
    env = dict(os.environ, NPY_DISABLE_CPU_FEATURES=" ".join(dict.fromkeys(already + above)))
    core = GENERIC_BLAS.get(platform.machine())
    if core:
        env["OPENBLAS_CORETYPE"] = core
    return env, above


def _probe(env) -> dict:
    run = subprocess.run([sys.executable, str(HERE / "dispatch_probe.py")], capture_output=True, text=True,
                         env=env, cwd=ROOT, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    return json.loads(run.stdout)


def compare(a: dict, b: dict) -> list:
    """Differences between two probes: decisions and costs exactly, errors within 1e-9°, scores within
    1e-9.  Returns a list of sentences (empty: the same)."""
    out = []
    assert a.keys() == b.keys()
    for key in a:
        x, y = a[key], b[key]
        if key.endswith(("_errors", "_error")) or key == "table2_scores":
            fx = np.array(_flat(x), dtype=float)
            fy = np.array(_flat(y), dtype=float)
            tol = SCORE_TOL if key == "table2_scores" else ERR_TOL_DEG
            same_inf = np.isnan(fx) == np.isnan(fy)
            bad = ~same_inf | (np.abs(np.nan_to_num(fx) - np.nan_to_num(fy)) > tol)
            if bad.any():
                out.append(f"{key}: {int(bad.sum())} values differ by up to "
                           f"{np.nanmax(np.abs(fx - fy)):.3g}")
        elif x != y:
            out.append(f"{key}: decisions differ")
    return out


def _flat(v):
    if isinstance(v, dict):
        return [z for k in sorted(v) for z in _flat(v[k])]
    if isinstance(v, list):
        return [z for w in v for z in _flat(w)]
    return [np.nan if v is None else v]


def test_compare_finds_a_changed_decision_and_a_moved_error():
    a = {"table2": {"A": {"j": "A"}}, "table2_errors": {"A": {"j": 1.0}}, "orders_ABDG_cost": [41, 39]}
    b = json.loads(json.dumps(a))
    assert compare(a, b) == []
    b["table2_errors"]["A"]["j"] = 1.0 + 1e-8
    assert compare(a, b) == ["table2_errors: 1 values differ by up to 1e-08"]
    b = json.loads(json.dumps(a))
    b["orders_ABDG_cost"] = [41, 40]
    assert compare(a, b) == ["orders_ABDG_cost: decisions differ"]


@pytest.mark.slow
def test_experiments_decide_the_same_with_numpy_dispatch_limited_to_the_baseline():
    env, above = limited_env()
    print(f"\nswitched off: {' '.join(above) or 'nothing (this CPU has no feature above the baseline)'}; "
          f"OpenBLAS core {env.get('OPENBLAS_CORETYPE', 'as found')}")
    as_found = _probe(dict(os.environ))
    limited = _probe(env)
    assert compare(as_found, limited) == []


@pytest.mark.slow
def test_precision_tests_pass_with_numpy_dispatch_limited_to_the_baseline():
    env, _ = limited_env()
    run = subprocess.run([sys.executable, "-m", "pytest", "-q", "-m", "precision", "-p", "no:xdist",
                          "-p", "no:cacheprovider", "tests"], capture_output=True, text=True, env=env,
                         cwd=ROOT, timeout=900)
    tail = run.stdout.strip().splitlines()[-1] if run.stdout.strip() else run.stderr[-500:]
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-2000:]
    assert " passed" in tail and "failed" not in tail, tail
