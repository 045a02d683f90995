"""An external plant swapped in by a scenario setting alone: a pythonfmu FMU of the chain with
stiffening springs (plants/stiff_chain.py), run by the Rust master against the Rust controller."""

import json
import subprocess

from conftest import ROOT


def test_the_stiffening_plant_fmu_runs_to_the_end_and_is_tracked(esaa, tmp_path):
    scenario = subprocess.run([ROOT / "scripts" / "build-external-fmu.sh"], check=True, cwd=ROOT,
                              capture_output=True, text=True).stdout.strip()
    out = tmp_path / "external"
    subprocess.run([esaa, "run", ROOT / scenario, "--out", out], check=True, cwd=ROOT)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["error"] is None
    assert metrics["steps"] == 10_000
    print(f"external stiffening plant: MSE true {metrics['mse_true_cm2']:.5f} cm2, "
          f"MSE est {metrics['mse_est_cm2']:.5f} cm2, K* {metrics['kstar']}")
    # Tracks the 1 cm sinusoid: mean squared error well below 1% of the reference power (0.5).
    assert metrics["mse_true_cm2"] < 0.005
