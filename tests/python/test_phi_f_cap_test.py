"""scripts/phi_f_cap_test.py: the φ_f test's tables from synthetic runs with known loci (no engine run)."""
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
sys.path.insert(0, str(ROOT))
import phi_f_cap_test as pt  # noqa: E402
from analysis.testing import make_synthetic_run  # noqa: E402


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    """φ_f = 0.05: a straight adhesive locus (|τ| = 0.3 p); φ_f = 0.2: one bending upward
    (|τ| = 0.2 p + 1e-3 p²); both against a kc = 0 locus |τ| = 0.2 p."""
    d = tmp_path_factory.mktemp("phi")
    for f, mu, b in ((0.05, 0.3, 0.0), (0.2, 0.2, 1e-3)):
        make_synthetic_run(str(d / pt.run_name(0.0, f)), mu=0.2, b=0.0, kc_ratio=0.0, noise=0.0)
        make_synthetic_run(str(d / pt.run_name(0.4, f)), mu=mu, b=b, kc_ratio=0.4, noise=0.0)
    return d


def test_fits_and_excess_follow_the_synthetic_loci(out, capsys):
    assert pt.main([str(out), "--analyse-only", "--phi-f", "0.05,0.2", "--kc-ratio", "0.4"]) == 0
    s = json.loads((out / "phi_f_cap_test.json").read_text())
    straight, curved = s["runs"]
    assert straight["mu0"] == pytest.approx(0.2, rel=0.01) and curved["mu0"] == pytest.approx(0.2, rel=0.01)
    assert straight["fits"]["1"]["mu"] == pytest.approx(0.3, rel=0.01)
    assert abs(straight["fits"]["1"]["b"]) < 1e-6
    assert curved["fits"]["1"]["b"] == pytest.approx(1e-3, rel=0.02)
    # Excess over μ_0 p: 0.1 <p> for the straight locus, 1e-3 <p²> (growing class by class) for the curved one.
    for row in straight["classes"]["rows"]:
        if row["n"]:
            assert row["mean_excess"] == pytest.approx(0.1 * row["mean_p"], rel=0.02)
    ex = [r["mean_excess"] for r in curved["classes"]["rows"] if r["n"] and r["factor"] == 1.0]
    assert len(ex) >= 3 and ex == sorted(ex) and ex[0] > 0
    # Synthetic runs have no checkpoint: the contact table says so instead of failing.
    assert "checkpoint/state.npz" in curved["contacts_missing"]
    md = (out / "phi_f_cap_test.md").read_text()
    assert "## Excess strength by pressure class" in md and "(not available: checkpoint/state.npz" in md


def test_bad_input_names_the_parameter(out, capsys):
    with pytest.raises(SystemExit):
        pt.main([str(out), "--analyse-only", "--phi-f", "0,0.2"])
    err = capsys.readouterr().err
    assert "--phi-f" in err and "(0, 1]" in err
    with pytest.raises(SystemExit):
        pt.main([str(out), "--analyse-only", "--kc-ratio", "-1"])
    assert "--kc-ratio" in capsys.readouterr().err
    # A φ_f without its runs: a clear error, exit status 2, nothing written for it.
    assert pt.main([str(out / "nothing"), "--analyse-only", "--phi-f", "0.1"]) == 2
    assert "kc0_phif0.1" in capsys.readouterr().err
    assert not (out / "nothing" / "phi_f_cap_test.md").exists()


def test_every_phi_f_gets_the_same_pressure_classes(out):
    s = pt.summarise(out, 0.4, [0.05, 0.2])
    e1, e2 = (r["classes"]["edges"] for r in s["runs"])
    assert e1 == e2 and len(e1) == 6 and e1[0] == 0
