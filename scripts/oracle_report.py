"""Reference lengths and the Nav2-style peer on the ROS maps (not a test).

For each ROS map at its own resolution: the largest 4-connected free region,
``--goals`` x ``--starts`` seeded start/goal pairs in it (cell centres with
exact clearance >= the largest c, so every pair is admissible at every c),
and for c = 0, 0.2 m and 0.35 m:

* the visibility-graph optimum (``fluidplan.bench.oracles.visibility``):
  median length in metres, the median lower/upper brackets and the worst
  relative gap (0 at c = 0, where it is exact), time per query;
* the Nav2-style peer (``fluidplan.bench.oracles.nav2``) with inscribed radius c,
  inflation 0.55 m, cost_scaling_factor 3.0: median length, median exact
  minimum clearance of its paths (``clearance.py``), and the median ratio of
  its length to the optimum at the same c.

A map whose queries at one c take longer than ``--budget`` seconds in total
stops there and says how many it answered.

Usage::

    python scripts/oracle_report.py [--maps DIR] [--goals 6] [--starts 5] [--seed 0]

Maps are read here (ROS map_server, trinary, unknown = blocked), not with
fluidplan's reader, so the report shares nothing with the planner.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np
import yaml
from PIL import Image
from scipy import ndimage

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from fluidplan.bench.oracles.clearance import ClearanceField  # noqa: E402
from fluidplan.bench.oracles.nav2 import Nav2Peer, _have_skfmm  # noqa: E402
from fluidplan.bench.oracles.visibility import VisibilityOracle  # noqa: E402

MAPS = ("warehouse", "depot", "tb3_sandbox", "willow-2010-02-18-0.10")
CLEARANCES_M = (0.0, 0.2, 0.35)


def load_ros_map(folder: Path):
    """``free`` and resolution of a map_server map (trinary; unknown counts as blocked)."""
    meta = yaml.safe_load((folder / f"{folder.name}.yaml").read_text())
    img = np.asarray(Image.open(folder / meta["image"]).convert("L"), float)
    p = img / 255.0 if int(meta.get("negate", 0)) else (255.0 - img) / 255.0
    free = p < float(meta.get("free_thresh", 0.196))
    return free, float(meta["resolution"])


def pick_pairs(free, fld, res, rng, goals, starts):
    lab, _ = ndimage.label(free)
    big = np.argmax(np.bincount(lab.ravel())[1:]) + 1
    cells = np.argwhere(lab == big)[:, ::-1].astype(float)
    cand = cells[rng.permutation(len(cells))[:20000]]
    cand = cand[fld.points(cand) >= max(CLEARANCES_M) / res + 1e-6]
    gl = cand[:goals]
    st = cand[goals:goals + goals * starts].reshape(goals, starts, 2)
    return gl, st


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--maps", default=str(Path(__file__).resolve().parents[2]
                                           / "shared/benchmarks/rosmaps"))
    ap.add_argument("--names", default=",".join(MAPS))
    ap.add_argument("--goals", type=int, default=6)
    ap.add_argument("--starts", type=int, default=5)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--arc-segments", type=int, default=24)
    ap.add_argument("--budget", type=float, default=150.0,
                    help="seconds of visibility queries per (map, c) before stopping")
    args = ap.parse_args(argv)
    print(f"nav2 field: {'skfmm.travel_time' if _have_skfmm() else 'scipy Dijkstra (8-conn)'};"
          f" arc polygons m = {args.arc_segments}; pairs {args.goals} goals x "
          f"{args.starts} starts; seed {args.seed}")
    for name in args.names.split(","):
        free, res = load_ros_map(Path(args.maps) / name)
        t0 = time.perf_counter()
        fld = ClearanceField(free)
        t_field = time.perf_counter() - t0
        rng = np.random.default_rng(args.seed)
        goals, starts = pick_pairs(free, fld, res, rng, args.goals, args.starts)
        npairs = goals.shape[0] * starts.shape[1]
        print(f"\n## {name}: {free.shape[1]}x{free.shape[0]} cells at {res} m, "
              f"{npairs} pairs, clearance field {t_field:.2f} s")
        print(f"{'c (m)':>6} {'done':>5} {'opt (m)':>9} {'lower':>9} {'upper':>9} "
              f"{'max gap':>9} {'s/query':>8} {'max s':>7} {'nodes':>7} | "
              f"{'nav2 (m)':>9} {'nav2/opt':>8} {'nav2 clr (m)':>12} {'nav2 s':>7}")
        for cm in CLEARANCES_M:
            c = cm / res
            t0 = time.perf_counter()
            oracle = VisibilityOracle(free, c, arc_segments=args.arc_segments, field=fld)
            t_build = time.perf_counter() - t0
            nodes = max(len(gr.x) for gr in oracle.graphs.values())
            lengths, lowers, uppers, gaps, times = [], [], [], [], []
            spent = 0.0
            done = 0
            for gi, g in enumerate(goals):
                for s in starts[gi]:
                    if spent > args.budget:
                        break
                    t0 = time.perf_counter()
                    r = oracle.query(s, g)
                    dt = time.perf_counter() - t0
                    spent += dt
                    times.append(dt)
                    done += 1
                    lengths.append(r.length * res)
                    lowers.append(r.lower * res)
                    uppers.append(r.upper * res)
                    gaps.append(r.gap)
            t0 = time.perf_counter()
            peer = Nav2Peer(free, res, robot_radius=cm, field=fld)
            plens, pclr, ratio = [], [], []
            k = 0
            for gi, g in enumerate(goals):
                for p in peer.plan(starts[gi], (int(g[0]), int(g[1]))):
                    if p.reached:
                        plens.append(p.length_m)
                        pclr.append(p.min_clearance_m)
                        if k < len(lengths) and math.isfinite(lengths[k]):
                            ratio.append(p.length_m / lengths[k])
                    k += 1
            t_peer = time.perf_counter() - t0
            fin = [v for v in lengths if math.isfinite(v)]

            def med(v):
                return float(np.median(v)) if len(v) else math.nan

            print(f"{cm:6.2f} {done:>2}/{npairs:<2} {med(fin):9.3f} "
                  f"{med([v for v in lowers if math.isfinite(v)]):9.3f} "
                  f"{med([v for v in uppers if math.isfinite(v)]):9.3f} "
                  f"{max([g for g in gaps if math.isfinite(g)], default=math.nan):9.2e} "
                  f"{np.mean(times):8.3f} {np.max(times):7.2f} {nodes:7d} | "
                  f"{med(plens):9.3f} {med(ratio):8.4f} {med(pclr):12.3f} {t_peer:7.1f}"
                  + (f"  ({len(fin)} reachable; graph built in {t_build:.2f} s;"
                     f" peer reached {len(plens)})"))
            sys.stdout.flush()


if __name__ == "__main__":
    main()
