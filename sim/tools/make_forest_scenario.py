#!/usr/bin/python3
"""Writes a benchmark scenario: a square arena with N random static obstacles
(circles and convex polygons, a third each kind, non-overlapping) and a spawn
region over the whole arena, so that `swarm_sim bench --robots R` places R
robots among them. The same arguments give the same file.

    make_forest_scenario.py --obstacles N [--size 40] [--seed 1] > forest_N.yaml
"""
import argparse
import math
import random
import sys


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--obstacles", type=int, required=True)
    parser.add_argument("--size", type=float, default=50.0, help="arena side (m)")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    if args.obstacles < 0 or args.size <= 2.0:
        print("make_forest_scenario.py: need --obstacles >= 0 and --size > 2", file=sys.stderr)
        return 2
    rng = random.Random(args.seed)
    placed = []  # (x, y, r) of each obstacle's bounding circle
    lines = [
        f"# Benchmark forest: {args.obstacles} static obstacles in a {args.size:g} m arena",
        f"# (sim/tools/make_forest_scenario.py --obstacles {args.obstacles}"
        f" --size {args.size:g} --seed {args.seed}).",
        f"name: forest_{args.obstacles}",
        f"description: benchmark, {args.obstacles} random static obstacles, robots spawned"
        " anywhere",
        f"arena: {{width: {args.size:g}, height: {args.size:g}}}",
        "time_step: 0.1",
        "step_limit: 2000",
        "sensor: {rays: 8, max_range: 2.0}",
        "obstacles:",
    ]
    attempts = 0
    while len(placed) < args.obstacles:
        attempts += 1
        if attempts > 1000 * (args.obstacles + 1):
            print("make_forest_scenario.py: arena too full", file=sys.stderr)
            return 2
        r = rng.uniform(0.15, 0.4)
        x = rng.uniform(1.0 + r, args.size - 1.0 - r)
        y = rng.uniform(1.0 + r, args.size - 1.0 - r)
        if any(math.hypot(x - px, y - py) < r + pr + 0.5 for px, py, pr in placed):
            continue
        placed.append((x, y, r))
        kind = len(placed) % 3
        if kind == 0:
            lines.append(f"  - circle: {{center: [{x:.3f}, {y:.3f}], radius: {r:.3f}}}")
        else:
            sides = 3 if kind == 1 else 5
            turn = rng.uniform(0.0, 2.0 * math.pi)
            points = ", ".join(
                f"[{x + r * math.cos(turn + 2 * math.pi * k / sides):.3f}, "
                f"{y + r * math.sin(turn + 2 * math.pi * k / sides):.3f}]"
                for k in range(sides))
            lines.append(f"  - polygon: [{points}]")
    if not placed:
        lines[-1] = "obstacles: []"
    lines += [
        "robots:",
        "  - {name: R1, start: [0.5, 0.5, 45], goal: [%.1f, %.1f]}" % (args.size - 1.0,
                                                                        args.size - 1.0),
        "spawn:",
        f"  start_region: {{min: [0.4, 0.4], max: [{args.size - 0.4:g}, {args.size - 0.4:g}]}}",
        f"  goal_region: {{min: [0.5, 0.5], max: [{args.size - 0.5:g}, {args.size - 0.5:g}]}}",
    ]
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
