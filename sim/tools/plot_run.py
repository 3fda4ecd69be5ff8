#!/usr/bin/python3
"""Figures of simulator runs: the robots' trajectories and the learning curves.

Reads one or more run folders written by `swarm_sim run ... --out DIR`:
  DIR/summary.json       scenario, controller, seeds, step_limit, ... (one object)
  DIR/episodes.csv       episode,robot,steps,reached,collisions,path_length,seed
                         (and shortest_path, not used here)
                         (one row per robot per episode; reached is 0/1)
  DIR/trajectories.csv   episode,t,robot,x,y,theta,seed (optional; may hold only
                         some episodes)
  DIR/scenario.json      arena, static and moving obstacles, robots' starts and
                         goals (needed for the trajectory figure only)

Writes, each as PNG (150 dpi) and SVG:
  trajectories   per run folder: the arena, its obstacles (moving ones at their
                 first waypoint, with their path), the robots' starts and goals
                 and each robot's path in one episode (default: the last episode
                 in trajectories.csv, first seed), a dot where it stopped and
                 whether it reached its goal.
  convergence    steps per episode (mean over robots) and success rate per
                 episode (share of robots at their goal), mean over the seeds of
                 each controller with a band (min..max, or mean +- s.d. from 3
                 seeds on); one line per controller, all run folders together.

Without --out, the trajectory figure of a run goes into its folder and the
convergence figure into the first folder. With --out, all go there; the
trajectory figures are then named trajectories_<scenario>_<controller> when
several folders are given. The paths written are printed, one per line.
Bad input (missing file, malformed row) gives one line on stderr, exit code 2.

  /usr/bin/python3 sim/tools/plot_run.py RUN_DIR [RUN_DIR ...] [--out OUT_DIR]
      [--episode N] [--seed S] [--smooth W] [--title TEXT]
"""
import argparse
import csv
import json
import math
import os
import re
import sys
from dataclasses import dataclass, field

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402
from matplotlib import patches  # noqa: E402
from matplotlib.legend_handler import HandlerTuple  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

PROG = "plot_run.py"
DPI = 150
DEFAULT_ROBOT_RADIUS = 0.2
DEFAULT_GOAL_RADIUS = 0.3
STATIC_FACE, STATIC_EDGE = "#b0b0b0", "#505050"
MOVING_COLOUR = "#d95f02"
COLOURS = plt.get_cmap("tab10").colors


class InputError(Exception):
    """Bad input, reported as `plot_run.py: WHERE: MESSAGE` with exit code 2."""

    def __init__(self, where, message):
        super().__init__(f"{where}: {message}")


def warn(message):
    print(f"{PROG}: {message}", file=sys.stderr)


# ---------------------------------------------------------------- CSV files


@dataclass(frozen=True)
class Column:
    name: str
    convert: object  # str -> value, raises ValueError
    expected: str  # what a valid value is, for the error message


def to_index(text):
    value = int(text)
    if value < 0:
        raise ValueError(text)
    return value


def to_flag(text):
    value = int(text)
    if value not in (0, 1):
        raise ValueError(text)
    return value


def to_number(text):
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


INDEX = "a non-negative integer"
NUMBER = "a finite number"
EPISODE_COLUMNS = (
    Column("episode", to_index, INDEX),
    Column("robot", to_index, INDEX),
    Column("steps", to_number, NUMBER),
    Column("reached", to_flag, "0 or 1"),
    Column("collisions", to_number, NUMBER),
    Column("path_length", to_number, NUMBER),
    Column("seed", int, "an integer"),
)
TRAJECTORY_COLUMNS = (
    Column("episode", to_index, INDEX),
    Column("t", to_number, NUMBER),
    Column("robot", to_index, INDEX),
    Column("x", to_number, NUMBER),
    Column("y", to_number, NUMBER),
    Column("theta", to_number, NUMBER),
    Column("seed", int, "an integer"),
)


def open_text(path):
    try:
        return open(path, newline="", encoding="utf-8-sig")
    except FileNotFoundError:
        raise InputError(path, "not found") from None
    except OSError as error:
        raise InputError(path, f"cannot read: {error.strerror}") from None


def read_csv(path, columns):
    """Yields one list per data row: the values of `columns`, in that order.

    The header names the columns (any order, extra ones allowed); every row must
    have as many fields as the header, blank lines are skipped."""
    with open_text(path) as handle:
        reader = csv.reader(handle)
        try:
            header = next(reader, None)
            if header is None:
                raise InputError(path, "empty file, expected a header line")
            header = [name.strip() for name in header]
            missing = [column.name for column in columns if column.name not in header]
            if missing:
                raise InputError(f"{path}:1", "header lacks column(s) " + ", ".join(missing))
            width = len(header)
            picks = [(header.index(column.name), column) for column in columns]
            converters = [(index, column.convert) for index, column in picks]
            for row in reader:
                if not row:
                    continue
                if len(row) != width:
                    raise InputError(f"{path}:{reader.line_num}",
                                     f"expected {width} columns, got {len(row)}")
                try:
                    yield [convert(row[index]) for index, convert in converters]
                except ValueError:
                    raise InputError(f"{path}:{reader.line_num}",
                                     bad_field_message(row, picks)) from None
        except (csv.Error, UnicodeDecodeError) as error:
            raise InputError(f"{path}:{reader.line_num}", f"unreadable CSV: {error}") from None


def bad_field_message(row, picks):
    for index, column in picks:
        try:
            column.convert(row[index])
        except ValueError:
            return f"column '{column.name}': expected {column.expected}, got '{row[index]}'"
    return "bad value"


# ---------------------------------------------------------------- JSON files


def read_json_object(path):
    with open_text(path) as handle:
        try:
            value = json.load(handle)
        except json.JSONDecodeError as error:
            raise InputError(f"{path}:{error.lineno}", f"invalid JSON: {error.msg}") from None
        except UnicodeDecodeError as error:
            raise InputError(path, f"not UTF-8 text: {error}") from None
    if not isinstance(value, dict):
        raise InputError(path, "expected a JSON object")
    return value


def is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and math.isfinite(value)


JSON_KINDS = {"number": is_number, "string": lambda v: isinstance(v, str),
              "list": lambda v: isinstance(v, list), "object": lambda v: isinstance(v, dict)}


def get(obj, key, kind, where, default=None):
    """obj[key] checked to be of `kind` (a key of JSON_KINDS); `default` when
    absent and a default is given, else an InputError."""
    if key not in obj:
        if default is not None:
            return default
        raise InputError(where, f"missing '{key}'")
    value = obj[key]
    if not JSON_KINDS[kind](value):
        raise InputError(where, f"'{key}' should be a {kind}, got {json.dumps(value)[:40]}")
    return value


def as_point(value, where, size=2):
    """A list of at least `size` numbers as a tuple of its first `size` ones."""
    if not (isinstance(value, list) and len(value) >= size
            and all(is_number(v) for v in value[:size])):
        raise InputError(where, f"expected a list of {size} numbers, got "
                         f"{json.dumps(value)[:40]}")
    return tuple(float(v) for v in value[:size])


def get_point(obj, key, where, size=2):
    return as_point(get(obj, key, "list", where), f"{where}.{key}", size)


def get_points(obj, key, where, least):
    value = get(obj, key, "list", where)
    if len(value) < least:
        raise InputError(where, f"'{key}' needs at least {least} points")
    return [as_point(p, f"{where}.{key}[{i}]") for i, p in enumerate(value)]


# ---------------------------------------------------------------- the inputs


@dataclass
class Robot:
    name: str
    start: tuple  # x, y, theta; None if unknown
    radius: float
    goal: tuple = None  # x, y
    goal_radius: float = DEFAULT_GOAL_RADIUS


@dataclass
class MovingObstacle:
    name: str
    radius: float
    loop: bool
    path: list  # (x, y) waypoints


@dataclass
class Scenario:
    width: float
    height: float
    obstacles: list = field(default_factory=list)  # (type, geometry) pairs
    moving: list = field(default_factory=list)
    robots: list = field(default_factory=list)


@dataclass
class Trajectory:
    episode: int
    seed: int
    several_seeds: bool  # the file holds more than one seed
    paths: dict  # robot -> numpy array of rows (t, x, y, theta), in time order


@dataclass
class Run:
    folder: str
    scenario_name: str
    controller: str
    step_limit: float
    seed_order: list  # summary.json's seeds
    outcomes: dict  # seed -> episode -> robot -> (steps, reached)
    scenario: Scenario = None
    trajectory: Trajectory = None


def read_summary(path):
    summary = read_json_object(path)
    scenario = get(summary, "scenario", "string", path)
    controller = get(summary, "controller", "string", path)
    step_limit = get(summary, "step_limit", "number", path, default=0)
    seeds = get(summary, "seeds", "list", path, default=[])
    return scenario, controller, step_limit, [s for s in seeds if isinstance(s, int)]


def read_outcomes(path):
    outcomes = {}
    for episode, robot, steps, reached, _, _, seed in read_csv(path, EPISODE_COLUMNS):
        outcomes.setdefault(seed, {}).setdefault(episode, {})[robot] = (steps, reached)
    return outcomes


def read_obstacle(obj, where):
    """A static obstacle as (type, geometry), None (with a warning) if unknown."""
    kind = get(obj, "type", "string", where)
    if kind == "circle":
        return kind, (get_point(obj, "center", where), get(obj, "radius", "number", where))
    if kind == "polygon":
        return kind, get_points(obj, "points", where, least=3)
    if kind == "segment":
        return kind, get_points(obj, "points", where, least=2)[:2]
    warn(f"{where}: unknown obstacle type '{kind}', not drawn")
    return None


def read_moving_obstacle(obj, index, where):
    mode = get(obj, "mode", "string", where, default="back_and_forth")
    if mode not in ("back_and_forth", "loop"):
        raise InputError(where, f"'mode' should be back_and_forth or loop, got '{mode}'")
    return MovingObstacle(name=get(obj, "name", "string", where, default=f"O{index + 1}"),
                          radius=get(obj, "radius", "number", where),
                          loop=mode == "loop",
                          path=get_points(obj, "path", where, least=1))


def read_robot(obj, index, where):
    start = get(obj, "start", "list", where)
    if len(start) >= 3:
        start = as_point(start, f"{where}.start", size=3)
    else:  # no heading
        start = as_point(start, f"{where}.start") + (0.0,)
    goal = get_point(obj, "goal", where) if "goal" in obj else None
    return Robot(name=get(obj, "name", "string", where, default=f"R{index + 1}"),
                 start=start,
                 radius=get(obj, "radius", "number", where, default=DEFAULT_ROBOT_RADIUS),
                 goal=goal,
                 goal_radius=get(obj, "goal_radius", "number", where,
                                 default=DEFAULT_GOAL_RADIUS))


def read_scenario(path):
    data = read_json_object(path)
    arena = get(data, "arena", "object", path)
    scenario = Scenario(width=get(arena, "width", "number", f"{path}: arena"),
                        height=get(arena, "height", "number", f"{path}: arena"))
    if scenario.width <= 0 or scenario.height <= 0:
        raise InputError(f"{path}: arena", "width and height should be positive")
    for i, obj in enumerate(get(data, "obstacles", "list", path, default=[])):
        where = f"{path}: obstacles[{i}]"
        obstacle = read_obstacle(as_object(obj, where), where)
        if obstacle is not None:
            scenario.obstacles.append(obstacle)
    for i, obj in enumerate(get(data, "moving_obstacles", "list", path, default=[])):
        where = f"{path}: moving_obstacles[{i}]"
        scenario.moving.append(read_moving_obstacle(as_object(obj, where), i, where))
    for i, obj in enumerate(get(data, "robots", "list", path, default=[])):
        where = f"{path}: robots[{i}]"
        scenario.robots.append(read_robot(as_object(obj, where), i, where))
    return scenario


def as_object(value, where):
    if not isinstance(value, dict):
        raise InputError(where, "expected a JSON object")
    return value


def read_trajectory(path, episode, seed, seed_order):
    """The rows of one episode of one seed, streaming through the file.

    episode/seed None: the last episode present (for that seed) and the first
    seed (in summary.json's order, else the smallest). None if nothing fits."""
    kept = {}  # seed -> (episode, rows of that episode)
    seeds_seen = set()
    for row in read_csv(path, TRAJECTORY_COLUMNS):
        row_episode, row_seed = row[0], row[6]
        seeds_seen.add(row_seed)
        if (episode is not None and row_episode != episode) or \
                (seed is not None and row_seed != seed):
            continue
        best = kept.get(row_seed)
        if best is None or row_episode > best[0]:
            kept[row_seed] = (row_episode, [row])
        elif row_episode == best[0]:
            best[1].append(row)
    if not kept:
        return None
    chosen = next((s for s in seed_order if s in kept), min(kept))
    chosen_episode, rows = kept[chosen]
    by_robot = {}
    for _, t, robot, x, y, theta, _ in rows:
        by_robot.setdefault(robot, []).append((t, x, y, theta))
    paths = {robot: np.array(sorted(points)) for robot, points in sorted(by_robot.items())}
    return Trajectory(chosen_episode, chosen, len(seeds_seen) > 1, paths)


def load_run(folder, episode, seed):
    """Everything of one run folder the figures need; trajectory and scenario may
    be None (with a message on stderr): then no trajectory figure."""
    if not os.path.isdir(folder):
        raise InputError(folder, "no such folder")
    scenario_name, controller, step_limit, seed_order = read_summary(
        os.path.join(folder, "summary.json"))
    run = Run(folder, scenario_name, controller, step_limit, seed_order,
              read_outcomes(os.path.join(folder, "episodes.csv")))
    if not run.outcomes:
        warn(f"{os.path.join(folder, 'episodes.csv')}: no episodes")
    trajectories = os.path.join(folder, "trajectories.csv")
    geometry = os.path.join(folder, "scenario.json")
    if not os.path.isfile(trajectories) or os.path.getsize(trajectories) == 0:
        warn(f"{trajectories}: missing or empty, no trajectory figure")
    elif not os.path.isfile(geometry):
        warn(f"{geometry}: missing, no trajectory figure")
    else:
        run.scenario = read_scenario(geometry)
        run.trajectory = read_trajectory(trajectories, episode, seed, seed_order)
        if run.trajectory is None:
            wanted = [f"episode {episode}" if episode is not None else "",
                      f"seed {seed}" if seed is not None else ""]
            wanted = " and ".join(w for w in wanted if w) or "any episode"
            warn(f"{trajectories}: no rows for {wanted}, no trajectory figure")
    return run


# ---------------------------------------------------------------- trajectory figure


def draw_arena(ax, scenario):
    ax.add_patch(patches.Rectangle((0, 0), scenario.width, scenario.height, fill=False,
                                   edgecolor="black", linewidth=3, zorder=2))


def draw_static_obstacles(ax, scenario):
    style = dict(facecolor=STATIC_FACE, edgecolor=STATIC_EDGE, linewidth=1, zorder=2)
    for kind, geometry in scenario.obstacles:
        if kind == "circle":
            center, radius = geometry
            ax.add_patch(patches.Circle(center, radius, **style))
        elif kind == "polygon":
            ax.add_patch(patches.Polygon(geometry, closed=True, **style))
        else:
            (x0, y0), (x1, y1) = geometry
            ax.plot([x0, x1], [y0, y1], color=STATIC_EDGE, linewidth=3,
                    solid_capstyle="round", zorder=2)


def draw_path_arrows(ax, points, loop, arrow_length):
    """An arrowhead in the middle of each segment (both ways: back and forth)."""
    style = "-|>" if loop else "<|-|>"
    for (x0, y0), (x1, y1) in zip(points, points[1:]):
        dx, dy = x1 - x0, y1 - y0
        length = math.hypot(dx, dy)
        if length == 0:
            continue
        half = min(arrow_length, 0.6 * length) / 2 / length
        mx, my = (x0 + x1) / 2, (y0 + y1) / 2
        ax.annotate("", xy=(mx + half * dx, my + half * dy),
                    xytext=(mx - half * dx, my - half * dy),
                    arrowprops=dict(arrowstyle=style, color=MOVING_COLOUR, lw=1.2,
                                    mutation_scale=12, shrinkA=0, shrinkB=0),
                    zorder=3)


def draw_moving_obstacles(ax, scenario):
    arrow_length = 0.05 * max(scenario.width, scenario.height)
    for obstacle in scenario.moving:
        first = obstacle.path[0]
        ax.add_patch(patches.Circle(first, obstacle.radius, facecolor=MOVING_COLOUR,
                                    alpha=0.35, hatch="////", edgecolor=MOVING_COLOUR,
                                    linewidth=1.2, zorder=3))
        ax.annotate(obstacle.name, (first[0], first[1] + obstacle.radius), xytext=(0, 2),
                    textcoords="offset points", ha="center", va="bottom", fontsize=8,
                    color=MOVING_COLOUR, zorder=3)
        if len(obstacle.path) < 2:
            continue
        points = obstacle.path + ([first] if obstacle.loop else [])
        ax.plot([p[0] for p in points], [p[1] for p in points], linestyle="--",
                color=MOVING_COLOUR, linewidth=1, zorder=3)
        draw_path_arrows(ax, points, obstacle.loop, arrow_length)


def shared_goal(robots):
    goals = [robot.goal for robot in robots if robot.goal is not None]
    if len(goals) != len(robots) or not goals:
        return None
    first = goals[0]
    if all(math.dist(goal, first) < 1e-9 for goal in goals):
        return first, max(robot.goal_radius for robot in robots)
    return None


def draw_goals(ax, robots, colours):
    common = shared_goal(robots)
    if common is not None:
        goals = [(common[0], common[1], "black", "G")]
    else:
        goals = [(robot.goal, robot.goal_radius, colours[i], f"G{i + 1}")
                 for i, robot in enumerate(robots) if robot.goal is not None]
    for center, radius, colour, label in goals:
        ax.add_patch(patches.Circle(center, radius, fill=False, edgecolor=colour,
                                    linestyle="--", linewidth=1.5, zorder=3))
        ax.annotate(label, (center[0], center[1] + radius), xytext=(0, 2),
                    textcoords="offset points", ha="center", va="bottom", fontsize=9,
                    fontweight="bold", color=colour, zorder=3)


def episode_start(run, robot_index, robot):
    """(x, y, theta) where the robot started the plotted episode: the first point
    of its trajectory (starts may change between episodes; scenario.json holds
    those of the first one), else the scenario's start."""
    path = run.trajectory.paths.get(robot_index)
    if path is not None:
        return tuple(path[0, 1:4])
    return robot.start


def draw_start(ax, start, radius, colour):
    x, y, theta = start
    ax.add_patch(patches.Circle((x, y), radius, facecolor=colour, alpha=0.45,
                                edgecolor=colour, linewidth=1, zorder=4))
    tip = 1.6 * radius
    ax.plot([x, x + tip * math.cos(theta)], [y, y + tip * math.sin(theta)], color=colour,
            linewidth=1.2, zorder=4)


def robots_of(run):
    """The scenario's robots, plus default ones for higher indices in the data."""
    robots = list(run.scenario.robots)
    indices = set(run.trajectory.paths)
    for episodes in run.outcomes.values():
        for robots_done in episodes.values():
            indices.update(robots_done)
    for i in range(len(robots), max(indices, default=-1) + 1):
        robots.append(Robot(name=f"R{i + 1}", start=None, radius=DEFAULT_ROBOT_RADIUS))
    return robots


def outcome_text(run, robot_index):
    trajectory = run.trajectory
    result = run.outcomes.get(trajectory.seed, {}).get(trajectory.episode, {}).get(robot_index)
    if result is None:
        return "no result"
    return "reached" if result[1] else "not reached"


def draw_robot_paths(ax, run, robots, colours):
    """Each robot's path, a dot where it stopped; the legend handles and texts."""
    handles, labels = [], []
    for i, robot in enumerate(robots):
        path = run.trajectory.paths.get(i)
        style = dict(color=colours[i], linewidth=1.6)
        if path is None:
            status = "no trajectory"
        else:
            ax.plot(path[:, 1], path[:, 2], zorder=5, **style)
            ax.plot(path[-1, 1], path[-1, 2], "o", color=colours[i], markersize=6,
                    markeredgecolor="black", markeredgewidth=0.8, zorder=6)
            status = outcome_text(run, i)
        handles.append(Line2D([], [], marker="o", markeredgecolor="black",
                              markeredgewidth=0.8, **style))
        labels.append(f"{robot.name} ({status})")
    return handles, labels


def legend_extras(scenario):
    handles, labels = [], []
    if scenario.obstacles:
        handles.append(patches.Patch(facecolor=STATIC_FACE, edgecolor=STATIC_EDGE))
        labels.append("obstacle")
    if scenario.moving:
        handles.append(patches.Patch(facecolor=MOVING_COLOUR, alpha=0.35, hatch="////",
                                     edgecolor=MOVING_COLOUR))
        labels.append("moving obstacle\n(first waypoint, path)")
    return handles, labels


def trajectory_title(run):
    title = f"{run.scenario_name}: {run.controller}, episode {run.trajectory.episode}"
    if run.trajectory.several_seeds:
        title += f", seed {run.trajectory.seed}"
    return title


def plot_trajectories(run, base, title):
    scenario = run.scenario
    robots = robots_of(run)
    colours = [COLOURS[i % len(COLOURS)] for i in range(len(robots))]
    axes_width = 7.0
    axes_height = min(max(axes_width * scenario.height / scenario.width, 3.0), 9.0)
    fig, ax = plt.subplots(figsize=(axes_width + 2.8, axes_height + 1.0))
    draw_arena(ax, scenario)
    draw_static_obstacles(ax, scenario)
    draw_moving_obstacles(ax, scenario)
    draw_goals(ax, robots, colours)
    for i, (robot, colour) in enumerate(zip(robots, colours)):
        start = episode_start(run, i, robot)
        if start is not None:
            draw_start(ax, start, robot.radius, colour)
    handles, labels = draw_robot_paths(ax, run, robots, colours)
    extra_handles, extra_labels = legend_extras(scenario)
    ax.legend(handles + extra_handles, labels + extra_labels, loc="upper left",
              bbox_to_anchor=(1.02, 1.0), fontsize=9, frameon=False)
    margin = 0.03 * max(scenario.width, scenario.height)
    ax.set_xlim(-margin, scenario.width + margin)
    ax.set_ylim(-margin, scenario.height + margin)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or trajectory_title(run))
    return save(fig, base)


# ---------------------------------------------------------------- convergence figure


@dataclass
class Series:
    """One seed of one run: per-episode values."""
    episodes: np.ndarray
    steps: np.ndarray  # mean over robots
    success: np.ndarray  # share of robots that reached their goal


def series_of(run):
    series = []
    for seed in sorted(run.outcomes):
        episodes = sorted(run.outcomes[seed])
        results = [run.outcomes[seed][e].values() for e in episodes]
        steps = [sum(steps for steps, _ in rs) / len(rs) for rs in results]
        success = [sum(reached for _, reached in rs) / len(rs) for rs in results]
        series.append(Series(np.array(episodes), np.array(steps), np.array(success)))
    return series


def group_by_controller(runs):
    """Controller label -> list of Series (one per seed), in the order of the runs.
    Labels carry the scenario when the runs hold more than one scenario."""
    several_scenarios = len({run.scenario_name for run in runs}) > 1
    groups = {}
    for run in runs:
        label = f"{run.scenario_name}: {run.controller}" if several_scenarios \
            else run.controller
        groups.setdefault(label, []).extend(series_of(run))
    return {label: series for label, series in groups.items() if series}


def moving_average(values, window):
    """Trailing mean over up to `window` values (fewer at the start)."""
    if window <= 1:
        return values
    sums = np.cumsum(np.insert(values.astype(float), 0, 0.0))
    upper = np.arange(1, len(values) + 1)
    lower = np.maximum(upper - window, 0)
    return (sums[upper] - sums[lower]) / (upper - lower)


def spread(series, attribute, window):
    """Episodes, mean, band low and high over the series (per episode, over the
    series holding that episode): min..max, or mean +- s.d. from 3 series on."""
    episodes = np.unique(np.concatenate([s.episodes for s in series]))
    table = np.full((len(series), len(episodes)), np.nan)
    for row, s in enumerate(series):
        table[row, np.searchsorted(episodes, s.episodes)] = \
            moving_average(getattr(s, attribute), window)
    present = ~np.isnan(table)
    count = present.sum(axis=0)
    mean = np.nansum(table, axis=0) / count
    if len(series) >= 3:
        squares = np.nansum((table - mean) ** 2, axis=0)
        std = np.sqrt(squares / np.maximum(count - 1, 1))
        return episodes, mean, mean - std, mean + std
    return episodes, mean, np.nanmin(table, axis=0), np.nanmax(table, axis=0)


def band_text(count):
    if count == 1:
        return "1 seed"
    return f"{count} seeds, band " + ("mean \u00b1 s.d." if count >= 3 else "min..max")


def plot_convergence(runs, window, base, title):
    groups = group_by_controller(runs)
    if not groups:
        warn("no episodes in any run folder, no convergence figure")
        return []
    fig, (ax_steps, ax_success) = plt.subplots(2, 1, sharex=True, figsize=(9, 7),
                                               gridspec_kw={"height_ratios": [3, 2]})
    step_limits = sorted({run.step_limit for run in runs if run.step_limit > 0})
    panels = ((ax_steps, "steps", (0.0, max(step_limits, default=np.inf))),
              (ax_success, "success", (0.0, 1.0)))
    handles, labels = [], []
    for i, (label, series) in enumerate(groups.items()):
        colour = COLOURS[i % len(COLOURS)]
        for ax, attribute, bounds in panels:
            episodes, mean, low, high = spread(series, attribute, window)
            line, = ax.plot(episodes, mean, color=colour, linewidth=1.5)
            if len(series) > 1:  # a s.d. band may cross the bounds: cut it there
                band = ax.fill_between(episodes, np.clip(low, *bounds),
                                       np.clip(high, *bounds), color=colour, alpha=0.2,
                                       linewidth=0)
        handles.append((band, line) if len(series) > 1 else line)
        labels.append(f"{label} ({band_text(len(series))})")
    for step_limit in step_limits:
        ax_steps.axhline(step_limit, color="grey", linestyle=":", linewidth=1)
        ax_steps.annotate(f"step limit {step_limit:g}", (0, step_limit),
                          xycoords=("axes fraction", "data"), xytext=(3, 3),
                          textcoords="offset points", fontsize=8, color="grey")
    smoothing = f" (moving average of {window})" if window > 1 else ""
    ax_steps.set_ylabel("steps per episode" + smoothing)
    ax_success.set_ylabel("success rate" + smoothing)
    ax_success.set_ylim(-0.03, 1.03)
    ax_success.set_xlabel("episode")
    ax_success.xaxis.set_major_locator(MaxNLocator(integer=True))
    for ax in (ax_steps, ax_success):
        ax.grid(True, alpha=0.3)
    ax_steps.legend(handles, labels, handler_map={tuple: HandlerTuple(ndivide=1)},
                    fontsize=9, loc="best")
    scenarios = ", ".join(dict.fromkeys(run.scenario_name for run in runs))
    ax_steps.set_title(title or f"{scenarios}: learning curves")
    fig.tight_layout()
    return save(fig, base)


# ---------------------------------------------------------------- output


def save(fig, base):
    paths = [base + ".png", base + ".svg"]
    try:
        fig.savefig(paths[0], dpi=DPI, bbox_inches="tight")
        fig.savefig(paths[1], bbox_inches="tight", metadata={"Date": None})
    except OSError as error:
        raise InputError(error.filename or base, f"cannot write: {error.strerror}") from None
    finally:
        plt.close(fig)
    for path in paths:
        print(path, flush=True)
    return paths


def safe_name(text):
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "run"


def trajectory_bases(runs, out_dir):
    """Output path (without extension) of each run's trajectory figure."""
    if out_dir is None:
        return [os.path.join(run.folder, "trajectories") for run in runs]
    if len(runs) == 1:
        return [os.path.join(out_dir, "trajectories")]
    names = [f"trajectories_{safe_name(run.scenario_name)}_{safe_name(run.controller)}"
             for run in runs]
    bases, used = [], set()
    for run, name in zip(runs, names):
        if names.count(name) > 1:  # same scenario and controller, e.g. other seeds
            name += "_" + safe_name(os.path.basename(os.path.abspath(run.folder)))
        candidate, n = name, 2
        while candidate in used:
            candidate, n = f"{name}_{n}", n + 1
        used.add(candidate)
        bases.append(os.path.join(out_dir, candidate))
    return bases


# ---------------------------------------------------------------- command line


def non_negative(text):
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text}")
    return value


def positive(text):
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text}")
    return value


def parse_args(argv):
    parser = argparse.ArgumentParser(prog=PROG, description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("runs", nargs="+", metavar="RUN_DIR", help="a swarm_sim --out folder")
    parser.add_argument("--out", metavar="OUT_DIR", help="write all figures here")
    parser.add_argument("--episode", type=non_negative, metavar="N",
                        help="episode of the trajectory figure (default: the last one)")
    parser.add_argument("--seed", type=int, metavar="S",
                        help="seed of the trajectory figure (default: the first one)")
    parser.add_argument("--smooth", type=positive, default=1, metavar="W",
                        help="moving-average window of the learning curves (default 1)")
    parser.add_argument("--title", metavar="TEXT", help="title of every figure")
    return parser.parse_args(argv)


def main(argv=None):
    args = parse_args(argv)
    matplotlib.rcParams["svg.hashsalt"] = PROG  # reproducible SVG ids
    try:
        runs = [load_run(folder, args.episode, args.seed) for folder in args.runs]
        if args.out is not None:
            try:
                os.makedirs(args.out, exist_ok=True)
            except OSError as error:
                raise InputError(args.out, f"cannot create: {error.strerror}") from None
        for run, base in zip(runs, trajectory_bases(runs, args.out)):
            if run.trajectory is not None:
                plot_trajectories(run, base, args.title)
        out_dir = args.out if args.out is not None else runs[0].folder
        plot_convergence(runs, args.smooth, os.path.join(out_dir, "convergence"), args.title)
    except InputError as error:
        print(f"{PROG}: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
