"""``sphysics2d report accuracy`` on its reduced ladder."""

import math

import pytest

from refpaths import REFERENCE
from sphysics2d import cli
from sphysics2d.analysis.reports import LADDERS

# the reports run their ladders of runs (minutes)
pytestmark = pytest.mark.slow


def test_accuracy_report(tmp_path, capsys):
    data = REFERENCE.parent / "data" / "dambreak_front"
    if not data.is_dir():
        pytest.skip(f"validation data not found at {data}")
    out = tmp_path / "report"
    assert cli.main(["report", "accuracy", "-o", str(out), "-q"]) == 0
    md = (out / "accuracy.md").read_text()
    assert (out / "accuracy.png").stat().st_size > 10_000
    rows = [l for l in md.splitlines() if l.startswith("| ") and "%" in l]
    assert len(rows) >= 14
    errors = {}
    for row in rows:
        cells = [c.strip() for c in row.strip("|").split("|")]
        errors.setdefault(cells[0], []).append(float(cells[5].rstrip(" %")))
    for a in ("0.56", "0.4"):
        assert f"granular collapse runout, a = {a} (Lajeunesse law)" in errors
        assert f"granular collapse final height, a = {a} (H0)" in errors
    assert "residual speed" in md
    # the dam-break front within 6 % of the experiment at every resolution
    assert max(errors["dam break front (Koshizuka & Oka)"]) < 6.0
    # and each run says where it stands against the experiments' band
    dam_notes = [r.split("|")[7].strip() for r in rows
                 if r.startswith("| dam break front")]
    assert dam_notes and all("experiments' band" in n for n in dam_notes)
    # Poiseuille converges (DBC walls: first order)
    pois = errors["Poiseuille flow (profile L2)"]
    assert pois == sorted(pois, reverse=True)
    # mDBC's no-slip plane is the wall surface: a smaller error at every
    # rung of this ladder
    pois_m = errors["Poiseuille flow (profile L2), mDBC"]
    assert all(m < d for m, d in zip(pois_m, pois))
    # with h = 2.5 dx, eta = 0.01 h, the lattice sums no longer put a floor
    # under the error: mDBC's converges at second order (at least 1.5 on
    # every pair of rungs), DBC's at first, its no-slip plane an h-sized
    # distance beyond the wall
    pois_r = errors["Poiseuille flow (profile L2), mDBC, h = 2.5 dx, "
                    "eta = 0.01 h"]
    pois_rd = errors["Poiseuille flow (profile L2), h = 2.5 dx, eta = 0.01 h"]
    across = LADDERS["reduced"]["poiseuille"]
    orders = [math.log(pois_r[i] / pois_r[i + 1])
              / math.log(across[i + 1] / across[i]) for i in range(3)]
    assert min(orders) >= 1.5, orders
    assert pois_r[-1] < 1.5
    assert all(r < 0.5 * d for r, d in zip(pois_r, pois_rd))
    assert "dam break front (Koshizuka & Oka), mDBC" in errors
    couette = errors["Couette flow (profile L2)"]
    couette_m = errors["Couette flow (profile L2), mDBC"]
    assert all(m < 0.5 * d for m, d in zip(couette_m, couette))
    # DBC's Couette error falls at first order (its no-slip plane a spacing
    # off); mDBC's is below 0.2 % at every rung (the line is reproduced)
    c_across = LADDERS["reduced"]["couette"]
    c_order = (math.log(couette[-2] / couette[-1])
               / math.log(c_across[-1] / c_across[-2]))
    assert c_order > 0.8, c_order
    assert max(couette_m) < 0.2
    assert "lambda = " in md
    assert "Self-convergence" in md and "Observed order of the self" in md
    # the tank at rest, started with volumes that tile the lattice at
    # h = 2 dx: the finest rung (dx 2 cm) within 1 % of rho g H, either wall
    assert errors["hydrostatic tank (bottom pressure)"][-1] < 1.0
    assert errors["hydrostatic tank (bottom pressure), mDBC + delta-SPH"][-1] < 1.0
    assert "still water tank (lowest row's pressure), DBC" in errors
    assert "still water tank (lowest row's pressure), mDBC + delta-SPH" in errors
    assert "Observed order" in md


def test_stability_report(tmp_path):
    """Every stiff scene ends stable, degraded (particles lost, counted) or
    stopped by a named guard or a limit: never a silent garbage run."""
    out = tmp_path / "report"
    assert cli.main(["report", "stability", "-o", str(out), "-q"]) == 0
    rows = [l.strip("|").split("|") for l in
            (out / "stability.md").read_text().splitlines()[2:]]
    outcomes = {r[1].strip(): r[2].strip() for r in rows}
    assert len(outcomes) >= 20
    assert not any(o.startswith("unstable") for o in outcomes.values()), outcomes
    assert outcomes["fixed dt 10x the stable one"].startswith("stopped: ")
    assert outcomes["symplectic, CFL 2.0"].startswith("stopped: ")
    assert outcomes["predictor-corrector, CFL 0.4"] == "stable"
    assert outcomes["explicit viscosity, eta_max = 1e5 Pa s, 3 s wall limit"] \
        == "limit reached"
    assert outcomes["implicit viscosity, eta_max = 1e5 Pa s"] == "stable"
    assert all(o.split(":")[0] in ("stable", "degraded", "stopped",
                                   "limit reached", "refused")
               for o in outcomes.values())
