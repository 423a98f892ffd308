import json
from pathlib import Path

import numpy as np

from gwac.cli import main
from gwac.scenario import load_scenario
from gwac.visibility import build_visibility

FIXTURE = Path(__file__).parent / "fixtures" / "fig5"


def test_fig5_golden_matrices():
    expected = json.loads((FIXTURE / "expected.json").read_text())
    g = build_visibility(load_scenario(FIXTURE / "fig5.yaml"))
    np.testing.assert_allclose(np.round(g.A, 4), np.array(expected["A"]), atol=1e-9)
    np.testing.assert_array_equal(g.B, np.array(expected["B"]))
    np.testing.assert_allclose(g.nodes, np.array(expected["nodes"]))


def test_cli_plan_exact(tmp_path, capsys):
    out = tmp_path / "plan.json"
    assert main(["plan", "fig5", "--method", "exact", "--out", str(out), "--quiet"]) == 0
    data = json.loads(out.read_text())
    assert data["status"] == "ok"
    assert data["vertices"] == [9, 10]
