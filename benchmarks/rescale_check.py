"""How well the paper's rescaling rule holds in the FE: a bilayer and its trilayer routes.

The rule (the paper's Fig. 4): a trilayer rescaled from a bilayer design (same L with a new λ,
or same λ with a new L) keeps the bilayer's H/L. For bilayer crosses of substrate-fe / kg-fe
(the cross's coverage, substrate thinned) at several λ and L, `kiricalc rescale --verify`
solves the bilayer and each feasible route on the quick level; this prints each FE H/L and its
ratio to the bilayer's.

Run:  python benchmarks/rescale_check.py [LAM@L,...]   (default
1.03@40mm,1.05@20mm,1.15,1.2,1.3,1.5;
      L = 40 mm where it is not given)
Nothing is asserted.
"""

import json
import subprocess
import sys


def main(lams):
    print(
        "| bilayer λ | route | L [mm] | λ | FE H/L | FE λ_c | closed-form H/L | FE over the "
        "bilayer's |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for item in lams:
        lam, _, size = item.partition("@")
        out = subprocess.run(
            [
                sys.executable,
                "-m",
                "kiricalc",
                "rescale",
                "--lam",
                lam,
                "--L",
                size or "40mm",
                "--substrate",
                "substrate-fe",
                "--kirigami",
                "kg-fe",
                "--verify",
                "--json",
                "--model",
                "paper",
            ],
            capture_output=True,
            text=True,
        )
        if out.returncode not in (0, 3):
            print(f"| {lam} | failed: {out.stderr.strip()} | | | | | | |")
            continue
        checks = json.loads(out.stdout)["verify"]
        base = checks[0]["hl_fe"]
        for c in checks:
            lam_c = "-" if c["lam_c"] is None else f"{c['lam_c']:.4f}"
            print(
                f"| {lam} | {c['design']} | {1e3 * c['L']:.1f} | {c['lam']:.4f} | {c['hl_fe']:.4f} "
                "| "
                f"{lam_c} | {c['hl_predicted']:.4f} | {c['hl_fe'] / base:.3f} |",
                flush=True,
            )


if __name__ == "__main__":
    main((sys.argv[1] if len(sys.argv) > 1 else "1.03@40mm,1.05@20mm,1.15,1.2,1.3,1.5").split(","))
