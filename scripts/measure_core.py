#!/usr/bin/env python3
"""Measures the core issue's targets with xcs_bench and prints Markdown tables.

Learning: median (and min/max) over 10 seeds of
  - exploit accuracy and explore problems to 100% on the 6-, 11- and
    20-multiplexer (N = 400, 800, 2000; 5,000, 15,000, 60,000 problems),
  - steps to food on the six mazes after 10,000 explore trials, N = 2000,
    XCS-GD and plain XCS (--gradient off).
Speed: explore problems/s (mux) and environment steps/s (Maze5), one process
at a time, median of 3 runs.

  python3 scripts/measure_core.py [--bench build/release/sim/xcs_bench] [--jobs 2]
Results also go to runs/measure_core/results.json.
"""
import argparse
import concurrent.futures
import json
import os
import statistics
import subprocess
import sys

MUX = [(6, 400, 5000), (11, 800, 15000), (20, 2000, 60000)]
MAZES = ["woods1", "woods2", "maze4", "maze5", "maze6", "woods14"]


def run(bench, args):
    out = subprocess.run([bench] + args + ["--no-progress"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def spread(values):
    return statistics.median(values), min(values), max(values)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--bench", default="build/release/sim/xcs_bench")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--skip-speed", action="store_true")
    o = parser.parse_args()
    seeds = range(1, o.seeds + 1)
    results = {"mux": [], "maze": [], "speed": []}
    pool = concurrent.futures.ThreadPoolExecutor(max_workers=o.jobs)

    print("## Multiplexer learning (median over %d seeds)\n" % o.seeds)
    print("| problem | N | explore problems | final accuracy median (min-max) | problems to 100% median (max) |")
    print("|---|---|---|---|---|")
    for bits, pop, problems in MUX:
        runs = list(pool.map(lambda s: run(o.bench, ["mux", "--bits", str(bits), "--pop", str(pop),
                                                     "--problems", str(problems), "--seed", str(s)]), seeds))
        acc = spread([r["final_accuracy"] for r in runs])
        reach = [r["problems_to_full_accuracy"] for r in runs]
        reached = [x for x in reach if x is not None]
        reach_text = "%d (%s)" % (statistics.median(reached), max(reached) if len(reached) == len(reach) else "%d/%d never" % (len(reach) - len(reached), len(reach))) if reached else "never"
        print("| %d-mux | %d | %d | %.4f (%.4f-%.4f) | %s |" % (bits, pop, problems, *acc, reach_text))
        results["mux"].append({"bits": bits, "N": pop, "problems": problems, "runs": runs})
        sys.stdout.flush()

    print("\n## Mazes: steps to food over the last 500 exploit trials after 10,000 explore trials, N = 2000 (median over %d seeds)\n" % o.seeds)
    print("| maze | optimum | XCS-GD median (min-max) | within 5%? | plain XCS median (min-max) |")
    print("|---|---|---|---|---|")
    for maze in MAZES:
        row = {}
        for gradient in ("on", "off"):
            runs = list(pool.map(lambda s: run(o.bench, ["maze", "sim/mazes/%s.txt" % maze, "--pop", "2000",
                                                         "--trials", "10000", "--seed", str(s),
                                                         "--gradient", gradient]), seeds))
            row[gradient] = runs
        optimum = row["on"][0]["optimal_steps"]
        gd = spread([r["final_steps"] for r in row["on"]])
        plain = spread([r["final_steps"] for r in row["off"]])
        print("| %s | %.3f | %.3f (%.3f-%.3f) | %s | %.3f (%.3f-%.3f) |" % (
            maze, optimum, *gd, "yes" if gd[0] <= 1.05 * optimum else "no", *plain))
        results["maze"].append({"maze": maze, "optimum": optimum, "gd": row["on"], "plain": row["off"]})
        sys.stdout.flush()

    if not o.skip_speed:
        print("\n## Speed (single thread, one process at a time, median of 3 runs)\n")
        print("| run | rate |")
        print("|---|---|")
        speed_runs = [("6-mux N=400, 10,000 problems", ["mux", "--bits", "6", "--pop", "400", "--problems", "10000"], "explore_problems_per_s"),
                      ("11-mux N=800, 15,000 problems", ["mux", "--bits", "11", "--pop", "800", "--problems", "15000"], "explore_problems_per_s"),
                      ("20-mux N=2000, 60,000 problems", ["mux", "--bits", "20", "--pop", "2000", "--problems", "60000"], "explore_problems_per_s"),
                      ("Maze5 N=2000, 10,000 trials", ["maze", "sim/mazes/maze5.txt", "--pop", "2000", "--trials", "10000"], "env_steps_per_s")]
        for name, args, key in speed_runs:
            rates = [run(o.bench, args + ["--seed", str(s)])[key] for s in (1, 2, 3)]
            unit = "explore problems/s" if key.startswith("explore") else "environment steps/s"
            print("| %s | %s %s |" % (name, format(int(statistics.median(rates)), ","), unit))
            results["speed"].append({"name": name, "rates": rates, "unit": unit})
            sys.stdout.flush()

    os.makedirs("runs/measure_core", exist_ok=True)
    with open("runs/measure_core/results.json", "w") as f:
        json.dump(results, f)


if __name__ == "__main__":
    main()
