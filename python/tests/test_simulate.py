"""``kanegen.simulate`` gives the CSV of ``kanegen simulate`` (its columns and values) and
its summary, for System A and System B; overrides and a scenario as a mapping."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import kanegen
from conftest import ROOT, cli, cli_json


@pytest.mark.parametrize("scenario", ["bian2017_impact_absorber", "soft_capture_fx", "soft_capture_6d_c1_quat"])
def test_simulate_gives_the_cli_csv(scenario: str, tmp_path: Path) -> None:
    report = cli_json("simulate", f"scenarios/{scenario}.yaml", "--out", str(tmp_path))
    csv = pd.read_csv(tmp_path / f"{scenario}.csv")
    result = kanegen.simulate(f"scenarios/{scenario}.yaml")
    assert list(result) == list(csv.columns)
    frame = pd.DataFrame(result)
    pd.testing.assert_frame_equal(frame, csv, check_exact=True)
    assert result.scenario == scenario
    assert result.model == report["model"] and result.solver == report["solver"]
    assert result.summary == report["summary"]
    assert result.counts["accepted"] == report["steps"]
    assert result.error is None


def test_a_bare_name_is_a_shipped_scenario() -> None:
    a = kanegen.simulate("soft_capture_fx")
    b = kanegen.simulate(ROOT / "scenarios" / "soft_capture_fx.yaml")
    np.testing.assert_array_equal(a["x0_d"], b["x0_d"])


def test_overrides_are_the_scenario_with_those_parameters(tmp_path: Path) -> None:
    text = (ROOT / "scenarios" / "soft_capture_fx.yaml").read_text()
    assert "  c: 1.0\n" in text
    path = tmp_path / "fx_c05.yaml"
    path.write_text(text.replace("  c: 1.0\n", "  c: 0.5\n"))
    cli("simulate", str(path), "--out", str(tmp_path))
    csv = pd.read_csv(tmp_path / "fx_c05.csv")
    result = kanegen.simulate("scenarios/soft_capture_fx.yaml", c=0.5)
    pd.testing.assert_frame_equal(pd.DataFrame(result), csv, check_exact=True)
    base = kanegen.simulate("scenarios/soft_capture_fx.yaml")
    assert any(not np.array_equal(base[k], result[k]) for k in base)


def test_a_scenario_as_a_mapping() -> None:
    result = kanegen.simulate(
        {
            "model": "bian2017",
            "parameters": {"c": 0.02},
            "initial": {"u1": 0.01},
            "duration": 2.0,
            "output_step": 0.1,
            "integrator": {"method": "dopri5", "rtol": 1e-10, "atol": 1e-13},
            "outputs": ["q1", "u1", "s", "energy"],
        },
        name="free_decay",
    )
    assert result.scenario == "free_decay"
    assert list(result) == ["t", "q1", "u1", "s", "energy"]
    assert len(result["t"]) == 21
    np.testing.assert_allclose(result["t"], np.linspace(0, 2, 21), atol=1e-12)
    assert result["u1"][0] == 0.01
    # The same motion from solve_ivp with the native right-hand side.
    from scipy.integrate import solve_ivp

    b = kanegen.load("bian2017").bind(c=0.02)
    y0 = np.zeros(8)
    y0[2] = 0.01
    sol = solve_ivp(b.rhs(), (0, 2), y0, method="DOP853", rtol=1e-12, atol=1e-14, t_eval=result["t"])
    np.testing.assert_allclose(sol.y[2], result["u1"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(sol.y[3], result["s"], rtol=0, atol=1e-9)


def test_a_run_that_stops_early_raises_with_its_partial_result() -> None:
    with pytest.raises(kanegen.SimulationError, match="the run stopped at") as caught:
        kanegen.simulate(
            {
                "model": "double_pendulum",
                "driven": {"q1": "tan(t)"},
                "duration": 3.0,
                "output_step": 0.1,
                "outputs": ["q1", "q2"],
            }
        )
    partial = caught.value.result
    assert 0 < len(partial["t"]) < 31
    assert partial.error is not None


def test_a_bad_scenario_names_file_line_and_field(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("model: bian2017\nduration: 1\noutputz: [u1]\n")
    with pytest.raises(ValueError, match=r"(?s)unknown field `outputz`.*bad\.yaml:3:1"):
        kanegen.simulate(path)
