"""Error against time on builtin:cornell: a link-error sweep for two basis pairs against the
Monte Carlo reference.

    pip install matplotlib            # besides the hofcr wheel (README.md, "Python")
    python link_error_sweep.py [--samples 512] [--hofcr PATH] [--out sweep.png]

The reference comes from `hofcr reference builtin:cornell --samples N --out ref.csv` (run
once and cached next to the plot); the error is the per-vertex relative L1 error of the
vertex irradiance, sum over vertices and channels of |E - E_ref| over that of E_ref. The
reference's own noise (about 1/sqrt(N) per vertex) is a floor under every curve.
"""

import argparse
import csv
import pathlib
import shutil
import subprocess
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import hofcr  # noqa: E402

SCENE = "builtin:cornell"
PAIRS = [("constant", "linear"), ("linear", "quadratic")]
LINK_ERRORS = [1e-2, 3e-3, 1e-3, 3e-4, 1e-4]


def reference(exe, samples, path):
    if not path.exists():
        t = time.perf_counter()
        subprocess.run(
            [exe, "reference", SCENE, "--samples", str(samples), "--out", str(path)],
            check=True,
            stdout=subprocess.DEVNULL,
        )
        print(f"reference: {samples} paths per vertex in {time.perf_counter() - t:.1f} s")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return np.array([[float(r[k]) for k in ("irr_r", "irr_g", "irr_b")] for r in rows])


def main():
    here = pathlib.Path(__file__).resolve().parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=512)
    ap.add_argument("--hofcr", default=shutil.which("hofcr") or str(here.parents[1] / "target/release/hofcr"))
    ap.add_argument("--out", default="link_error_sweep.png")
    args = ap.parse_args()
    out = pathlib.Path(args.out)
    ref = reference(args.hofcr, args.samples, out.with_name(f"cornell-ref-{args.samples}.csv"))

    fig, ax = plt.subplots(figsize=(6, 4))
    for rb, ib in PAIRS:
        times, errors = [], []
        for le in LINK_ERRORS:
            r = hofcr.bake(SCENE, radiosity_basis=rb, irradiance_basis=ib, link_error=le)
            assert r.irradiance.shape == ref.shape, "the reference is of another scene"
            err = np.abs(r.irradiance - ref).sum() / np.abs(ref).sum()
            seconds = r.stats["solve_seconds"]
            times.append(seconds)
            errors.append(100 * err)
            print(
                f"{rb}/{ib} link_error {le:g}: {100 * err:.2f}% in {seconds:.3f} s "
                f"({r.stats['leaf_elements']} leaves)"
            )
        ax.plot(times, errors, "o-", label=f"{rb}/{ib}")
        for t, e, le in zip(times, errors, LINK_ERRORS):
            ax.annotate(f"{le:g}", (t, e), textcoords="offset points", xytext=(4, 4), fontsize=7)
    ax.set_xscale("log")
    ax.set_xlabel("solve time (s)")
    ax.set_ylabel("per-vertex error against Monte Carlo (%)")
    ax.set_title(f"{SCENE}: link error sweep ({args.samples}-path reference)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
