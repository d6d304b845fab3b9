"""Medians and ratios of tools/ompl_compare.sh's rounds: summary.py OUT ROUNDS."""
import csv
import statistics as st
import sys

out, rounds = sys.argv[1], int(sys.argv[2])


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def med(values):
    return st.median(values)


ratios = {"first wall": [], "first cpu": [], "states": [], "growth": []}
print("round  prrt first ms (wall/cpu)  OMPL first ms (wall/cpu)  states prrt/OMPL  growth k/CPU-s prrt/OMPL")
for r in range(1, rounds + 1):
    p = rows(f"{out}/prrt_{r}.csv")
    pf = [x for x in p if x["figure"] == "first"]
    pg = [x for x in p if x["figure"] == "growth"]
    of = rows(f"{out}/ompl_first_{r}.csv")
    og = rows(f"{out}/ompl_growth_{r}.csv")
    pw, pc = med(float(x["wall_seconds"]) * 1e3 for x in pf), med(float(x["cpu_seconds"]) * 1e3 for x in pf)
    ow, oc = med(float(x["wall_seconds"]) * 1e3 for x in of), med(float(x["cpu_seconds"]) * 1e3 for x in of)
    ps, os_ = med(int(x["states"]) for x in pf), med(int(x["states"]) for x in of)
    pgr = med(int(x["states"]) / float(x["cpu_seconds"]) for x in pg) / 1e3
    ogr = med(int(x["states"]) / float(x["cpu_seconds"]) for x in og) / 1e3
    ratios["first wall"].append(ow / pw)
    ratios["first cpu"].append(oc / pc)
    ratios["states"].append(ps / os_)
    ratios["growth"].append(pgr / ogr)
    print(f"{r:>5}  {pw:8.2f} / {pc:8.2f}      {ow:8.2f} / {oc:8.2f}      {ps:7.0f} / {os_:7.0f}   {pgr:8.1f} / {ogr:8.1f}")
print()
print(f"ratios over {rounds} rounds of {len(pf)} runs each: median [range]")
names = {
    "first wall": "time to first solution, OMPL / prrt (wall)",
    "first cpu": "time to first solution, OMPL / prrt (CPU)",
    "states": "tree states at first solution, prrt / OMPL",
    "growth": "tree growth per CPU-second, prrt / OMPL",
}
for k, label in names.items():
    v = ratios[k]
    print(f"  {label}: {med(v):.2f} [{min(v):.2f}, {max(v):.2f}]")
