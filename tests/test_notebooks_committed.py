"""The teaching notebooks: all twelve exist, one concept each, and are committed without outputs."""

import json
import re

import pytest

from imitlab.paths import REPO_ROOT

EXPECTED = ["00_tour", "01_robot", "02_motions", "03_motion_elements", "04_motion_symbols", "05_recognition",
            "06_dmp", "07_modifying", "08_experiment", "09_learning_order", "10_human_instructor",
            "11_you_as_instructor"]
NOTEBOOKS = sorted((REPO_ROOT / "notebooks").glob("*.ipynb"))


def test_all_ten_notebooks_exist():
    assert [p.stem for p in NOTEBOOKS] == EXPECTED


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_committed_stripped(path):
    nb = json.loads(path.read_text(encoding="utf-8"))
    code = [c for c in nb["cells"] if c["cell_type"] == "code"]
    assert code, f"{path.name} has no code cells"
    for i, c in enumerate(code):
        assert c.get("outputs") == [], f"{path.name}: code cell {i} has outputs"
        assert c.get("execution_count") is None, f"{path.name}: code cell {i} has an execution count"
    assert nb["cells"][0]["cell_type"] == "markdown" and nb["cells"][0]["source"], f"{path.name} opens without a title"
    # Run All must leave every 3D view open: no cell closes a viewer (viewers close with the kernel)
    for i, c in enumerate(code):
        closes = re.search(r"viewer\w*\.close\(\)", "".join(c["source"]))
        assert not closes, f"{path.name}: code cell {i} closes a viewer"
