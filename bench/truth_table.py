"""The worst error of the issue-17 checks on every bundled model and every model under
tests/models/, for each integrator (Euler, implicit, implicitfast, MuJoCo 4's discrete, RK4),
from random states with random controls (what ``attitude-lab validate`` runs), RK4 step check
on every step; with the orientation propagation check (informational under RK4: "info").

Run: ``python bench/truth_table.py [--steps 1500] [--seed 11]``; prints a Markdown table.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from attitude_lab.pipeline import execute
from attitude_lab.sim.harness import Simulation
from attitude_lab.sim.models import list_models, load_model
from attitude_lab.sim.policies import RandomPolicy

CHECKS = ("quat_propagation", "rk4_quat_step", "rk4_qvel_step", "subtree_angmom",
          "kinetic_energy", "potential_energy")
INTEGRATORS = ("euler", "implicit", "implicitfast", "discrete", "rk4")
SKIP = ("malformed", "static_only")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--seed", type=int, default=11)
    args = ap.parse_args()
    tests = Path(__file__).resolve().parents[1] / "tests" / "models"
    models = [n for n, _ in list_models()] + sorted(
        str(p) for p in tests.glob("*.xml") if p.stem not in SKIP)
    worst = {c: 0.0 for c in CHECKS}
    print("| model | integrator | steps | " + " | ".join(CHECKS) + " |")
    print("|---|---|---|" + "---|" * len(CHECKS))
    for path in models:
        for integ in INTEGRATORS:
            m, name = load_model(path)
            sim = Simulation(m, name=name, integrator=integ, random_state=True,
                             seed=args.seed, policy=RandomPolicy(args.seed), chunk_size=500,
                             rk4_check_every=1)
            r = execute(sim, args.steps)
            cells = []
            for c in CHECKS:
                row = r.check(c)
                if row.samples == 0 or math.isnan(row.max_error):
                    cells.append("n/a")
                    continue
                if row.informational:
                    cells.append(f"{row.max_error:.1e} (info)")
                    continue
                worst[c] = max(worst[c], row.max_error)
                cells.append(f"{row.max_error:.1e}" + ("" if row.passed else " FAIL"))
            div = " (diverged)" if "diverged" in r.info else ""
            print(f"| {Path(path).stem} | {integ} | {r.steps}{div} | " + " | ".join(cells)
                  + " |")
    print("| **worst** | | | " + " | ".join(f"**{worst[c]:.1e}**" for c in CHECKS) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
