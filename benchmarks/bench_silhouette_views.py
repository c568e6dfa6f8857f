"""How the silhouette angle's scatter between piles and between views depends on the number of views.

    PYTHONPATH=src python benchmarks/bench_silhouette_views.py --seeds 0,1,2,3 --save /tmp/piles   # DEM, then views
    PYTHONPATH=src python benchmarks/bench_silhouette_views.py --piles /tmp/piles                   # views only (s)

With ``--save DIR`` it first runs examples/rapeseed's own pile job (``bench_rapeseed_pile.pile_jobs``:
the quick profile, seed 002's optimum unless ``--point``) for each fill seed and keeps each final pile
as ``DIR/pile_seed<N>.npz`` (positions, radii); ``--piles DIR`` reads such files, so the views can be
varied without new DEM. Each pile is rendered from 24 azimuths 7.5 deg apart over 180 deg (a view
from the opposite side is the mirror image) and each view goes through the photo pipeline
(``measure_silhouette``). For 1, 2, 4, 8, 12 and 24 views evenly over 180 deg
(``silhouette_azimuths_deg``, the ``silhouette_views`` setting of the pile experiments) it prints
per pile the mean angle, the SD of those means between piles, the mean SD between the views of a
pile, and the view-sampling error: the n-view mean minus the 24-view mean of the same pile (what more
views can remove; the rest of the between-pile SD is the piles themselves).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))


def save_piles(seeds: list[int], point: dict[str, float], out: Path, project: Path, profile: str) -> None:
    from bench_rapeseed_pile import pile_jobs

    from demcal.workflow.experiments import _resolve

    out.mkdir(parents=True, exist_ok=True)
    for job in pile_jobs(project, profile, point, seeds, {}):
        c0 = time.process_time()
        res = _resolve(job["runner"])(job)
        np.savez(out / f"pile_seed{job['seed']}.npz", positions=res.state.positions, radii=res.state.radii)
        print(json.dumps({"seed": job["seed"], "cpu_s": round(time.process_time() - c0, 1),
                          "angle_silhouette_deg": res.responses["angle_silhouette_deg"], "flags": res.flags}),
              flush=True)


def views_table(files: list[Path]) -> dict:
    from demcal.experiments.pile import measure_silhouette, silhouette_azimuths_deg

    per = []
    for f in files:
        d = np.load(f)
        _, res = measure_silhouette(d["positions"], d["radii"], view_azimuths_deg=silhouette_azimuths_deg(24))
        per.append({r.view_azimuth_deg: r.angle_deg for r in res})
    ref = [float(np.mean(list(p.values()))) for p in per]
    out = {"piles": [f.name for f in files], "angles_by_azimuth_deg": per, "views": {}}
    for n in (1, 2, 4, 8, 12, 24):
        az = silhouette_azimuths_deg(n)
        means = [float(np.mean([p[a] for a in az])) for p in per]
        dev = [m - r for m, r in zip(means, ref, strict=True)]
        out["views"][n] = {
            "pile_means_deg": [round(m, 2) for m in means], "mean_deg": round(float(np.mean(means)), 2),
            "sd_between_piles_deg": round(float(np.std(means, ddof=1)), 2) if len(means) > 1 else None,
            "sd_between_views_deg": round(float(np.mean([np.std([p[a] for a in az], ddof=1) for p in per])), 2)
            if n > 1 else None,
            "view_sampling_rms_deg": round(float(np.sqrt(np.mean(np.square(dev)))), 2)}
        print(n, json.dumps(out["views"][n]), flush=True)
    return out


def main(argv=None) -> int:
    root = Path(__file__).resolve().parents[1]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--piles", type=Path, help="folder of pile_seed*.npz to measure")
    ap.add_argument("--save", type=Path, help="run the piles first and keep them here")
    ap.add_argument("--seeds", default="0,1,2,3")
    ap.add_argument("--point", default="X1=0.35,X2=0.377,X3=0.017,X4=0.016", help="seed 002's optimum")
    ap.add_argument("--project", type=Path, default=root / "examples/rapeseed/project.toml")
    ap.add_argument("--profile", default="quick")
    a = ap.parse_args(argv)
    folder = a.save or a.piles
    if folder is None:
        ap.error("give --save DIR (run piles) or --piles DIR (measure saved piles)")
    if a.save:
        point = {k: float(v) for k, v in (kv.split("=") for kv in a.point.split(","))}
        save_piles([int(s) for s in a.seeds.split(",")], point, a.save, a.project, a.profile)
    files = sorted(folder.glob("pile_seed*.npz"))
    if len(files) < 2:
        ap.error(f"{folder}: fewer than 2 pile_seed*.npz files")
    res = views_table(files)
    out = root / "benchmarks" / "results" / "local"
    out.mkdir(parents=True, exist_ok=True)
    (out / "silhouette_views.json").write_text(json.dumps(res, indent=1), encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
