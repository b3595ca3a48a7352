#!/usr/bin/env python3
"""Tables of the Moc side-by-side benchmarks from a Google Benchmark JSON file (docs/peers.md).

    bin/cullkit_bench --benchmark_filter=Moc --benchmark_repetitions=3 \
        --benchmark_out=moc.json --benchmark_out_format=json
    python3 bench/moc_summary.py moc.json

Prints Markdown: fill rates (Mtri/s) per set and size for each rasterizer with the ratio to MOC,
then per scene the share of hidden frustum survivors culled (share_H) and ms per view for each
method, and the pooled share (sum of culled_H / sum of H over the scenes). With repetitions the
medians are used; times and shares are from one run, so ratios are comparable.
"""
import collections
import json
import sys


def rows(path):
    data = json.load(open(path))
    runs = data["benchmarks"]
    medians = [b for b in runs if b.get("aggregate_name") == "median"]
    picked = medians if medians else [b for b in runs if b.get("run_type", "iteration") == "iteration"]
    for b in picked:
        if b.get("error_occurred"):
            continue
        name = b.get("run_name", b["name"]).split("/min_time")[0].split("/real_time")[0].split("/manual_time")[0]
        yield name.split("/"), b


def main(path):
    fill = collections.OrderedDict()
    occ = collections.OrderedDict()
    for parts, b in rows(path):
        if parts[0] == "BM_MocFill" and len(parts) == 4:
            fill.setdefault((parts[1], parts[2]), {})[parts[3]] = b.get("Mtri")
        elif parts[0] == "BM_MocOcclusion" and len(parts) == 3:
            occ.setdefault(parts[1], {})[parts[2]] = b
    if fill:
        # MOC first: the other columns carry their ratio to it.
        names = sorted({r for v in fill.values() for r in v}, key=lambda n: (n != "moc_avx2", n))
        print("| set | size | " + " | ".join(f"{n} Mtri/s" for n in names) + " |")
        print("|---" * (2 + len(names)) + "|")
        for (tset, size), v in fill.items():
            moc = v.get("moc_avx2")
            cells = []
            for n in names:
                r = v.get(n)
                if r is None:
                    cells.append("-")
                elif moc and n != "moc_avx2":
                    cells.append(f"{r:.2f} ({r / moc:.2f}x)")
                else:
                    cells.append(f"{r:.2f}")
            print(f"| {tset} | {size} | " + " | ".join(cells) + " |")
        print()
    if occ:
        methods = []
        for v in occ.values():
            for m in v:
                if m not in methods:
                    methods.append(m)
        print("| scene | H | " + " | ".join(f"{m}: share_H, ms, false culls" for m in methods) + " |")
        print("|---" * (2 + len(methods)) + "|")
        pooled = {m: [0.0, 0.0, 0.0, 0.0, 0.0] for m in methods}
        for scene, v in occ.items():
            h = next(iter(v.values()))["H"]
            cells = []
            for m in methods:
                b = v.get(m)
                if b is None:
                    cells.append("-")
                    continue
                cells.append(f"{b['share_H']:.2f}, {b['real_time']:.3f}, {int(b['false_culls'])}")
                pooled[m][0] += b["culled_H"]
                pooled[m][1] += b["H"]
                pooled[m][2] += b["false_culls"]
                pooled[m][3] += b.get("culled_H_obj", 0.0)
                pooled[m][4] += b.get("H_obj", 0.0)
            print(f"| {scene} | {int(h)} | " + " | ".join(cells) + " |")
        cells = [f"{p[0] / p[1]:.2f}, -, {int(p[2])}" if p[1] else "-" for p in pooled.values()]
        print("| pooled (units) | | " + " | ".join(cells) + " |")
        cells = [f"{p[3] / p[4]:.2f}" if p[4] else "-" for p in pooled.values()]
        print("| pooled (objects) | | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit("usage: moc_summary.py RESULTS.json")
    main(sys.argv[1])
