#!/usr/bin/python3
"""Transport benchmark: rule sharing between robot processes on one DDS domain.

Drives swarm_test_robot processes (one SwarmNode each) and measures, for N
robots each publishing rules one at a time at a fixed rate:
  - latency of a rule from the publisher's stamp (taken just before
    publish_rule in its control loop) to take_rule in each other robot's
    control loop (p50/p90/p99/max over every receipt); it includes the
    publisher's communication thread picking the rule up (publish_rule wakes
    it; before session 17 it polled its queue every 1 ms), the DDS write and
    delivery (shared memory, loopback profile), the receiver's
    communication thread (WaitSet wake-up, take, validation, conversion,
    queue push) and up to one control-loop period of the receiver
    (--loop-hz, 1 ms by default);
  - delivered rules/s (all receivers) and loss: attempted x (N-1) against
    the distinct (receiver, origin, sequence) receipts;
  - the sustained rate: the rate steps up and the highest with zero loss
    and p99 under --p99-limit-ms is reported.
Baselines in the same run: a 2-robot run at the lowest rate (the latency
floor; every p99 is also given as a ratio to it) and, for each N, the same
N processes with rule publishing off (only state and estimates) for
resident memory and CPU. --rss-minutes M adds a long run per N: N robots
publishing at --rss-rate and, at the same time on another domain, N robots
with rules off; VmRSS of every process every --rss-interval s, CSV and a
summary (after warm-up vs end, growth in KiB/min).

--security-compare instead measures rule sharing with DDS Security
(PKI-DH, Access-Permissions, AES-GCM-GMAC; identities from
scripts/make-swarm-security.sh) off and on in the same run: for every
--robots and --rate, --repeats runs per side, alternating, and the medians
of latency p50/p90/p99/max, the robots' CPU and discovery time with the
on / off ratios.

Run it inside scripts/in-private-netns.sh (scripts/bench_transport.sh does).
Output: a table on stdout, one JSON line per configuration (also in
OUT/results.jsonl), OUT/latency_<config>.csv, OUT/rss_<group>.csv.
"""

import argparse
import json
import math
import os
import selectors
import signal
import subprocess
import sys
import time

CLOCK_TICKS = os.sysconf("SC_CLK_TCK")
DOMAINS = list(range(80, 90))  # this benchmark's DDS domains


def monotonic():
    return time.clock_gettime(time.CLOCK_MONOTONIC)


def percentile(sorted_values, p):
    """Nearest-rank percentile of an ascending list (None if empty)."""
    if not sorted_values:
        return None
    rank = max(1, math.ceil(p / 100.0 * len(sorted_values)))
    return sorted_values[rank - 1]


def proc_rss_kib(pid):
    try:
        with open(f"/proc/{pid}/status") as status:
            for line in status:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return None


def proc_cpu_s(pid):
    """User plus system CPU seconds of a process (all its threads)."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS
    except (OSError, IndexError, ValueError):
        return None


def machine_busy_s():
    """CPU seconds the whole machine spent busy (all cores, /proc/stat)."""
    with open("/proc/stat") as f:
        fields = [int(x) for x in f.readline().split()[1:]]
    idle = fields[3] + (fields[4] if len(fields) > 4 else 0)
    return (sum(fields[:8]) - idle) / CLOCK_TICKS


def loadavg():
    with open("/proc/loadavg") as f:
        return [float(x) for x in f.read().split()[:3]]


class Robot:
    """One swarm_test_robot process and what it printed."""

    def __init__(self, robot, argv, stderr_path):
        self.robot = robot
        self.stderr = open(stderr_path, "w")
        self.process = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=self.stderr)
        os.set_blocking(self.process.stdout.fileno(), False)
        self.pending = b""
        self.ready = False
        self.members = set()
        self.publishing_t = None
        self.published_all = None
        self.summary = None
        self.closed = False

    def feed(self):
        try:
            chunk = os.read(self.process.stdout.fileno(), 65536)
        except BlockingIOError:
            return
        if not chunk:
            self.closed = True
            return
        self.pending += chunk
        *lines, self.pending = self.pending.split(b"\n")
        for line in lines:
            try:
                event = json.loads(line)
            except ValueError:
                continue
            kind = event.get("event")
            if kind == "ready":
                self.ready = True
            elif kind == "joined":
                self.members.add(event["member"])
            elif kind == "left":
                self.members.discard(event["member"])
            elif kind == "publishing":
                self.publishing_t = event["t"]
            elif kind == "published_all":
                self.published_all = event
            elif kind == "summary":
                self.summary = event

    def stop(self, timeout=15.0):
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
        deadline = monotonic() + timeout
        while self.process.poll() is None and monotonic() < deadline:
            time.sleep(0.05)
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        while not self.closed:
            self.feed()
            if not self.closed:
                time.sleep(0.01)
        self.stderr.close()


class Swarm:
    """N robot processes on one domain."""

    def __init__(self, args, n, domain, rate, rules, label, loop_hz, record_latency,
                 security=None):
        self.robots = []
        self.selector = selectors.DefaultSelector()
        self.label = label
        os.makedirs(os.path.join(args.out, "logs"), exist_ok=True)
        self.latency_files = {}
        for robot in range(1, n + 1):
            argv = [
                args.robot_bin, "--robot", str(robot), "--domain", str(domain),
                "--profiles", args.profiles, "--participant-profile", args.participant_profile,
                "--loop-hz", str(loop_hz), "--run-s", "86400",
                "--wait-members", str(n - 1), "--start-delay-ms", str(args.start_delay_ms),
            ]
            if security:
                argv += ["--security", os.path.join(security, f"robot-{robot}")]
            if rate > 0:
                argv += ["--rules", str(rules), "--rule-period-ms", repr(1000.0 / rate)]
            if record_latency and rate > 0:
                path = os.path.join(args.out, "logs", f"{label}_robot{robot}_receipts.csv")
                self.latency_files[robot] = path
                argv += ["--latency-out", path]
            stderr_path = os.path.join(args.out, "logs", f"{label}_robot{robot}.err")
            r = Robot(robot, argv, stderr_path)
            self.selector.register(r.process.stdout, selectors.EVENT_READ, r)
            self.robots.append(r)
        self.spawned = monotonic()

    def pump(self, seconds):
        """Reads the robots' output for up to `seconds`."""
        deadline = monotonic() + seconds
        while True:
            left = deadline - monotonic()
            if self.selector.get_map():
                for key, _ in self.selector.select(timeout=max(0.0, min(left, 0.2))):
                    robot = key.data
                    robot.feed()
                    if robot.closed:
                        self.selector.unregister(key.fileobj)
            elif left > 0:
                time.sleep(min(left, 0.2))
            if left <= 0:
                return

    def wait_until(self, condition, timeout):
        deadline = monotonic() + timeout
        while not condition():
            if monotonic() > deadline:
                return False
            if any(r.process.poll() is not None for r in self.robots):
                self.pump(0.2)
                return condition()
            self.pump(0.2)
        return True

    def all_joined(self):
        n = len(self.robots)
        return all(r.ready and len(r.members) >= n - 1 for r in self.robots)

    def pids(self):
        return [(r.robot, r.process.pid) for r in self.robots]

    def stop(self):
        self.stopped = monotonic()
        for r in self.robots:
            if r.process.poll() is None:
                r.process.send_signal(signal.SIGTERM)
        for r in self.robots:
            r.stop()
        self.selector.close()


def join_timeout(n):
    return 30.0 + 2.0 * n


def run_rules(args, n, rate, domain, label, seconds, security=None):
    """N robots, each publishing rate x seconds rules; the metrics as a dict.
    `security`: a folder from make-swarm-security.sh (robot-K identities), or None."""
    rules = max(1, round(rate * seconds))
    swarm = Swarm(args, n, domain, rate, rules, label, args.loop_hz, record_latency=True,
                  security=security)
    result = {"config": label, "robots": n, "rate_per_robot": rate, "seconds": seconds,
              "rules_per_robot": rules, "loop_hz": args.loop_hz, "domain": domain,
              "participant_profile": args.participant_profile, "loadavg_start": loadavg(),
              "security": bool(security), "pass": False}
    try:
        if not swarm.wait_until(swarm.all_joined, join_timeout(n)):
            result["error"] = "robots did not all see each other within %.0f s" % join_timeout(n)
            return result
        result["discovery_s"] = round(monotonic() - swarm.spawned, 3)
        if not swarm.wait_until(lambda: all(r.publishing_t for r in swarm.robots), 30):
            result["error"] = "robots did not start publishing"
            return result
        cpu_start = {pid: proc_cpu_s(pid) for _, pid in swarm.pids()}
        machine_start = machine_busy_s()
        wall_start = monotonic()
        rss_samples = []
        finish_by = monotonic() + 3 * seconds + 30
        while not all(r.published_all for r in swarm.robots) and monotonic() < finish_by:
            swarm.pump(2.0)
            rss_samples += [proc_rss_kib(pid) for _, pid in swarm.pids()]
        if not all(r.published_all for r in swarm.robots):
            result["error"] = "robots did not publish all their rules in time"
        swarm.pump(args.drain_s)  # let rules in flight arrive
        cpu_end = {pid: proc_cpu_s(pid) for _, pid in swarm.pids()}
        wall = monotonic() - wall_start
        rss_end = [x for x in (proc_rss_kib(pid) for _, pid in swarm.pids()) if x is not None]
        result["loadavg_end"] = loadavg()
        cpu = sum(cpu_end[p] - cpu_start[p] for p in cpu_end
                  if cpu_end[p] is not None and cpu_start[p] is not None)
        result["cpu_percent_of_one_core"] = round(100.0 * cpu / wall, 1)
        # Everything else on this (shared) machine meanwhile, 100 = one core.
        result["other_cpu_percent_of_one_core"] = round(
            100.0 * (machine_busy_s() - machine_start - cpu) / wall, 1)
        result["cpu_cores"] = os.cpu_count()
        result["rss_kib_end"] = {"mean": round(sum(rss_end) / len(rss_end)), "max": max(rss_end)}
        result["rss_kib_max_during"] = max([x for x in rss_samples if x] or [0])
    finally:
        swarm.stop()

    summaries = {r.robot: r.summary for r in swarm.robots}
    if any(s is None for s in summaries.values()):
        result["error"] = result.get("error", "") + " a robot printed no summary"
        return result
    attempted = {r: s["rules_attempted"] for r, s in summaries.items()}
    written = {r: s["rules_published"] for r, s in summaries.items()}
    expected = sum(attempted[o] * (n - 1) for o in attempted)
    result["attempted"] = sum(attempted.values())
    result["written_to_dds"] = sum(written.values())
    result["outgoing_queue_drops"] = sum(s["rules_dropped_outgoing"] for s in summaries.values())
    result["incoming_queue_drops"] = sum(s["rules_dropped_incoming"] for s in summaries.values())
    result["write_failures"] = sum(s["write_failures"] for s in summaries.values())
    result["rule_write_retries"] = sum(s.get("rule_write_retries", 0) for s in summaries.values())
    result["loop_overruns"] = sum(s["loop_overruns"] for s in summaries.values())
    result["loops"] = round(args.loop_hz * (swarm.stopped - swarm.spawned) * n)  # approx.

    # Every receipt, from the robots' --latency-out files.
    latencies = []
    receipt_times = []
    seen = set()
    duplicates = 0
    first_t = min(r.publishing_t for r in swarm.robots)
    last_receipt = first_t
    csv_path = os.path.join(args.out, f"latency_{label}.csv")
    with open(csv_path, "w") as out:
        out.write("receiver,origin,sequence,latency_us\n")
        for receiver, path in sorted(swarm.latency_files.items()):
            with open(path) as f:
                next(f, None)
                for line in f:
                    origin, sequence, latency_us, t = line.rstrip("\n").split(",")
                    key = (receiver, int(origin), int(sequence))
                    if key in seen:
                        duplicates += 1
                        continue
                    seen.add(key)
                    latencies.append(float(latency_us))
                    receipt_times.append(float(t))
                    last_receipt = max(last_receipt, float(t))
                    out.write(f"{receiver},{origin},{sequence},{latency_us}\n")
            os.remove(path)
    latencies.sort()
    received = len(latencies)
    result["expected_deliveries"] = expected
    result["received"] = received
    result["duplicates"] = duplicates
    result["lost"] = expected - received
    result["loss_fraction"] = (expected - received) / expected if expected else 0.0
    # Rules never written (the outgoing queue was full, or DataWriter::write
    # failed), and what DDS lost after a successful write (a history
    # overwritten before the receiver's communication thread took it).
    not_written = result["attempted"] - result["written_to_dds"]
    result["rules_not_written"] = not_written
    result["lost_in_dds"] = (expected - received - result["incoming_queue_drops"]
                             - not_written * (n - 1))
    result["receive_span_s"] = round(last_receipt - first_t, 3)
    result["offered_deliveries_per_s"] = n * (n - 1) * rate
    pub_first = first_t
    pub_last = max([r.published_all["t"] for r in swarm.robots if r.published_all] or [first_t])
    result["publish_span_s"] = round(pub_last - pub_first, 3)
    # Steady state: receipts in the middle 80 % of the publishing window.
    window = (pub_first + 0.1 * (pub_last - pub_first), pub_first + 0.9 * (pub_last - pub_first))
    if window[1] > window[0]:
        inside = sum(1 for t in receipt_times if window[0] <= t < window[1])
        result["delivered_rules_per_s"] = round(inside / (window[1] - window[0]), 1)
    else:
        result["delivered_rules_per_s"] = None
    result["publish_rate_achieved_per_robot"] = round(
        (rules - 1) / (pub_last - pub_first), 1) if pub_last > pub_first else None
    result["latency_us"] = {
        "count": received,
        "p50": percentile(latencies, 50), "p90": percentile(latencies, 90),
        "p99": percentile(latencies, 99), "max": latencies[-1] if latencies else None,
        "mean": round(sum(latencies) / received, 1) if received else None,
    }
    result["latency_csv"] = csv_path
    p99 = result["latency_us"]["p99"]
    result["pass"] = ("error" not in result and result["lost"] == 0 and duplicates == 0
                      and p99 is not None and p99 < args.p99_limit_ms * 1000.0)
    return result


def run_no_rules(args, n, domain, label, seconds):
    """N robots with rules off (state and estimates only): RSS and CPU."""
    swarm = Swarm(args, n, domain, 0, 0, label, args.loop_hz, record_latency=False)
    result = {"config": label, "robots": n, "rate_per_robot": 0, "seconds": seconds,
              "loop_hz": args.loop_hz, "domain": domain, "loadavg_start": loadavg(),
              "pass": False}
    try:
        if not swarm.wait_until(swarm.all_joined, join_timeout(n)):
            result["error"] = "robots did not all see each other"
            return result
        result["discovery_s"] = round(monotonic() - swarm.spawned, 3)
        swarm.pump(args.start_delay_ms / 1000.0)
        cpu_start = {pid: proc_cpu_s(pid) for _, pid in swarm.pids()}
        machine_start = machine_busy_s()
        wall_start = monotonic()
        swarm.pump(seconds + args.drain_s)
        wall = monotonic() - wall_start
        cpu_end = {pid: proc_cpu_s(pid) for _, pid in swarm.pids()}
        rss_end = [x for x in (proc_rss_kib(pid) for _, pid in swarm.pids()) if x is not None]
        result["loadavg_end"] = loadavg()
        cpu = sum(cpu_end[p] - cpu_start[p] for p in cpu_end
                  if cpu_end[p] is not None and cpu_start[p] is not None)
        result["cpu_percent_of_one_core"] = round(100.0 * cpu / wall, 1)
        # Everything else on this (shared) machine meanwhile, 100 = one core.
        result["other_cpu_percent_of_one_core"] = round(
            100.0 * (machine_busy_s() - machine_start - cpu) / wall, 1)
        result["cpu_cores"] = os.cpu_count()
        result["rss_kib_end"] = {"mean": round(sum(rss_end) / len(rss_end)), "max": max(rss_end)}
    finally:
        swarm.stop()
    if any(r.summary is None for r in swarm.robots):
        result["error"] = "a robot printed no summary"
    else:
        result["loop_overruns"] = sum(r.summary["loop_overruns"] for r in swarm.robots)
        result["loops"] = round(args.loop_hz * (swarm.stopped - swarm.spawned) * n)
    result["pass"] = "error" not in result
    return result


def slope_per_min(points):
    """Least-squares slope of (t_s, value) points, per minute."""
    if len(points) < 2:
        return None
    mt = sum(t for t, _ in points) / len(points)
    mv = sum(v for _, v in points) / len(points)
    den = sum((t - mt) ** 2 for t, _ in points)
    return 60.0 * sum((t - mt) * (v - mv) for t, v in points) / den if den else None


def rss_summary(samples, warmup_s):
    """samples: robot -> [(t_s, rss_kib)]; per-process warm-up/end/growth."""
    per_robot = {}
    for robot, points in samples.items():
        after = [(t, v) for t, v in points if t >= warmup_s]
        if not after:
            continue
        end_t = after[-1][0]
        second_half = [(t, v) for t, v in after if t >= end_t / 2.0]
        changes = [t for (t, v), (_, before) in zip(points[1:], points) if v != before]
        per_robot[robot] = {
            "growth_kib_per_min_second_half_fit": round(slope_per_min(second_half) or 0.0, 2),
            "rss_last_changed_s": round(changes[-1], 1) if changes else None,
            "rss_kib_after_warmup": after[0][1], "rss_kib_end": after[-1][1],
            "growth_kib_per_min_endpoints": round(
                (after[-1][1] - after[0][1]) / ((after[-1][0] - after[0][0]) / 60.0), 2)
            if after[-1][0] > after[0][0] else None,
            "growth_kib_per_min_fit": round(slope_per_min(after) or 0.0, 2),
            "rss_kib_max": max(v for _, v in points),
        }
    return per_robot


def run_rss(args, n, domains, label):
    """N robots publishing at --rss-rate and N with rules off, at the same time."""
    seconds = args.rss_minutes * 60.0
    rate = args.rss_rate
    rules = max(1, round(rate * max(10.0, seconds - 20.0)))
    groups = {
        "rules": Swarm(args, n, domains[0], rate, rules, f"{label}_rules", args.rss_loop_hz,
                       record_latency=False),
        "baseline": Swarm(args, n, domains[1], 0, 0, f"{label}_baseline", args.rss_loop_hz,
                          record_latency=False),
    }
    start = min(g.spawned for g in groups.values())
    samples = {g: {r: [] for r in range(1, n + 1)} for g in groups}
    csvs = {g: open(os.path.join(args.out, f"rss_{label}_{g}.csv"), "w") for g in groups}
    for f in csvs.values():
        f.write("time_s,robot,rss_kib\n")
    result = {"config": label, "robots": n, "rss_rate_per_robot": rate,
              "minutes": args.rss_minutes, "loop_hz": args.rss_loop_hz,
              "interval_s": args.rss_interval, "warmup_s": args.rss_warmup_s,
              "domains": domains, "loadavg_start": loadavg()}
    try:
        next_sample = monotonic()
        while monotonic() - start < seconds:
            for swarm in groups.values():
                swarm.pump(0.0)
            now = monotonic()
            if now >= next_sample:
                for g, swarm in groups.items():
                    for robot, pid in swarm.pids():
                        rss = proc_rss_kib(pid)
                        if rss is not None:
                            samples[g][robot].append((now - start, rss))
                            csvs[g].write(f"{now - start:.1f},{robot},{rss}\n")
                    csvs[g].flush()
                next_sample += args.rss_interval
            time.sleep(0.2)
        result["loadavg_end"] = loadavg()
    finally:
        for swarm in groups.values():
            swarm.stop()
        for f in csvs.values():
            f.close()
    for g, swarm in groups.items():
        per_robot = rss_summary(samples[g], args.rss_warmup_s)
        summaries = [r.summary for r in swarm.robots]
        entry = {"csv": csvs[g].name, "per_robot": per_robot,
                 "joined_all": swarm.all_joined()}
        if per_robot:
            vals = list(per_robot.values())
            entry["mean_rss_kib_after_warmup"] = round(
                sum(v["rss_kib_after_warmup"] for v in vals) / len(vals))
            entry["mean_rss_kib_end"] = round(sum(v["rss_kib_end"] for v in vals) / len(vals))
            entry["mean_growth_kib_per_min_fit"] = round(
                sum(v["growth_kib_per_min_fit"] for v in vals) / len(vals), 2)
            entry["max_growth_kib_per_min_fit"] = max(v["growth_kib_per_min_fit"] for v in vals)
            entry["max_growth_kib_per_min_second_half_fit"] = max(
                v["growth_kib_per_min_second_half_fit"] for v in vals)
        if all(s is not None for s in summaries):
            entry["rules_attempted"] = sum(s["rules_attempted"] for s in summaries)
            entry["rules_received"] = sum(s["rules_received"] for s in summaries)
            entry["expected_deliveries"] = sum(s["rules_attempted"] for s in summaries) * (n - 1)
            entry["incoming_queue_drops"] = sum(s["rules_dropped_incoming"] for s in summaries)
            entry["loop_overruns"] = sum(s["loop_overruns"] for s in summaries)
            entry["all_published"] = (all(r.published_all for r in swarm.robots)
                                      if g == "rules" else None)
        result[g] = entry
    b, r = result["baseline"], result["rules"]
    if b.get("mean_rss_kib_end") and r.get("mean_rss_kib_end"):
        result["rss_end_ratio_rules_vs_baseline"] = round(
            r["mean_rss_kib_end"] / b["mean_rss_kib_end"], 3)
    return result


def print_rss_table(groups, warmup_s):
    """groups: name -> rss_summary(...)"""
    print(f"(after warm-up = first sample at >= {warmup_s:g} s; fits are least squares)")
    print("| group | robot | RSS KiB after warm-up | RSS KiB end | growth KiB/min (fit) | "
          "growth KiB/min (end points) | growth KiB/min (2nd half, fit) | last change s | "
          "max KiB |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for g, per_robot in groups.items():
        for robot, v in sorted(per_robot.items()):
            print(f"| {g} | {robot} | {v['rss_kib_after_warmup']} | {v['rss_kib_end']} | "
                  f"{v['growth_kib_per_min_fit']} | {v['growth_kib_per_min_endpoints']} | "
                  f"{v['growth_kib_per_min_second_half_fit']} | {v['rss_last_changed_s']} | "
                  f"{v['rss_kib_max']} |")


def summarize_rss_files(paths, warmup_s):
    """Re-reads RSS CSVs (time_s, robot, rss_kib) and prints their summary."""
    groups = {}
    for path in paths:
        samples = {}
        with open(path) as f:
            next(f, None)
            for line in f:
                t, robot, rss = line.strip().split(",")
                samples.setdefault(int(robot), []).append((float(t), int(rss)))
        groups[os.path.basename(path)] = rss_summary(samples, warmup_s)
    print_rss_table(groups, warmup_s)
    for name, per_robot in groups.items():
        print(json.dumps({"rss_csv": name, "warmup_s": warmup_s, "per_robot": per_robot},
                         sort_keys=True))


def median(values):
    values = sorted(v for v in values if v is not None)
    if not values:
        return None
    middle = len(values) // 2
    return values[middle] if len(values) % 2 else (values[middle - 1] + values[middle]) / 2.0


def make_security_material(args, robots):
    """Identities robot-1..robot-N for every benchmark domain, partition "swarm"
    (swarm_test_robot's default), from scripts/make-swarm-security.sh."""
    folder = os.path.join(args.out, "security")
    if os.path.exists(folder):
        subprocess.run(["rm", "-rf", folder], check=True)
    subprocess.run([args.make_security, "init", "--out", folder, "--swarm", "swarm",
                    "--robots", str(robots), "--domain", f"{DOMAINS[0]}-{DOMAINS[-1]}"],
                   check=True, stdout=subprocess.DEVNULL)
    return folder


def run_security_compare(args, robot_counts, rates, domains, emit):
    """Security off and on, alternating, --repeats times per (robots, rate)."""
    material = make_security_material(args, max(robot_counts))
    summaries = []
    for n in robot_counts:
        for rate in rates:
            runs = {False: [], True: []}
            for repeat in range(args.repeats):
                order = (False, True) if repeat % 2 == 0 else (True, False)
                for secure in order:
                    label = f"n{n}_r{rate}_security_{'on' if secure else 'off'}_{repeat}"
                    r = run_rules(args, n, rate, next(domains), label, args.seconds,
                                  security=material if secure else None)
                    r["role"] = "security " + ("on" if secure else "off")
                    emit(r)
                    runs[secure].append(r)

            def figure(secure, key):
                if key in ("p50", "p90", "p99", "max", "mean"):
                    return median([(r.get("latency_us") or {}).get(key) for r in runs[secure]])
                return median([r.get(key) for r in runs[secure]])

            summary = {"config": f"n{n}_r{rate}_security", "robots": n, "rate_per_robot": rate,
                       "repeats": args.repeats, "participant_profile": args.participant_profile,
                       "loop_hz": args.loop_hz, "statistic": "median over repeats"}
            for secure in (False, True):
                side = "on" if secure else "off"
                summary[side] = {
                    "latency_us": {k: figure(secure, k) for k in ("p50", "p90", "p99", "max")},
                    "cpu_percent_of_one_core": figure(secure, "cpu_percent_of_one_core"),
                    "discovery_s": figure(secure, "discovery_s"),
                    "lost": sum(r.get("lost", 0) for r in runs[secure]),
                    "rule_write_retries": sum(r.get("rule_write_retries", 0) for r in runs[secure]),
                    "errors": [r["error"] for r in runs[secure] if "error" in r],
                }
            ratios = {}
            for key in ("p50", "p99"):
                off, on = summary["off"]["latency_us"][key], summary["on"]["latency_us"][key]
                ratios[f"latency_{key}"] = round(on / off, 2) if off and on else None
            off, on = (summary["off"]["cpu_percent_of_one_core"],
                       summary["on"]["cpu_percent_of_one_core"])
            ratios["cpu"] = round(on / off, 2) if off and on else None
            off, on = summary["off"]["discovery_s"], summary["on"]["discovery_s"]
            ratios["discovery"] = round(on / off, 2) if off and on else None
            summary["ratio_on_vs_off"] = ratios
            emit(summary)
            summaries.append(summary)
    print()
    print("| robots | rules/s per robot | security | p50 ms | p90 ms | p99 ms | max ms "
          "| CPU % of one core (robots) | discovery s | lost | write retries |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for summary in summaries:
        for side in ("off", "on"):
            f = summary[side]
            lat = f["latency_us"]
            print(f"| {summary['robots']} | {summary['rate_per_robot']} | {side} | "
                  + " | ".join(fmt(lat[k] / 1000.0 if lat[k] is not None else None, 2)
                               for k in ("p50", "p90", "p99", "max"))
                  + f" | {fmt(f['cpu_percent_of_one_core'])} | {fmt(f['discovery_s'], 2)} "
                  f"| {f['lost']} | {f['rule_write_retries']} |")
        print(f"| | | on / off | {summary['ratio_on_vs_off']['latency_p50']} | | "
              f"{summary['ratio_on_vs_off']['latency_p99']} | | "
              f"{summary['ratio_on_vs_off']['cpu']} | {summary['ratio_on_vs_off']['discovery']} | | |")
    print(f"\nmedians over {args.repeats} repeats per side, off and on alternating; latency: "
          "publisher's stamp before publish_rule to take_rule in each receiver's control loop; "
          f"profile {args.participant_profile}")


def fmt(x, digits=1):
    if x is None:
        return "-"
    if isinstance(x, float):
        return f"{x:.{digits}f}"
    return str(x)


def print_table(rows, floor_p99):
    print()
    print("| config | robots | rate/robot | p50 ms | p99 ms | max ms | p99/floor | "
          "delivered/s (offered) | lost / expected | in-queue drops | write failures | "
          "CPU % robots (others) |"
          " loop overruns | RSS KiB mean | RSS/no-rules | pass |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for r in rows:
        lat = r.get("latency_us") or {}
        ms = lambda v: fmt(v / 1000.0, 2) if v is not None else "-"
        ratio = (lat.get("p99") / floor_p99) if lat.get("p99") and floor_p99 else None
        rss = (r.get("rss_kib_end") or {}).get("mean")
        delivered = (f"{fmt(r.get('delivered_rules_per_s'), 0)} ({r.get('offered_deliveries_per_s')})"
                     if "delivered_rules_per_s" in r else "-")
        lost = (f"{r['lost']} / {r['expected_deliveries']}" if "lost" in r else "-")
        overruns = (f"{r['loop_overruns']}" + (f" / {r['loops']}" if "loops" in r else "")
                    if "loop_overruns" in r else "-")
        print(f"| {r['config']} | {r['robots']} | {r['rate_per_robot']} | {ms(lat.get('p50'))} | "
              f"{ms(lat.get('p99'))} | {ms(lat.get('max'))} | {fmt(ratio, 2)} | {delivered} | "
              f"{lost} | {r.get('incoming_queue_drops', '-')} | {r.get('write_failures', '-')} | "
              f"{fmt(r.get('cpu_percent_of_one_core'))} ({fmt(r.get('other_cpu_percent_of_one_core'))}) | "
              f"{overruns} | {fmt(rss)} | "
              f"{fmt(r.get('rss_ratio_vs_no_rules'), 3)} | "
              f"{'yes' if r.get('pass') else 'NO'}{' (' + r['error'] + ')' if 'error' in r else ''} |")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robot-bin", required=True, help="swarm_test_robot")
    parser.add_argument("--profiles", required=True, help="transport/profiles/swarm_profiles.xml")
    parser.add_argument("--participant-profile", default="swarm.participant.loopback")
    parser.add_argument("--robots", default="4,16", help="robot counts, e.g. 4,16")
    parser.add_argument("--seconds", type=float, default=20.0, help="publishing time per step")
    parser.add_argument("--rate", default="10,50,100,200,500",
                        help="rules/s per robot: one rate, or the steps to climb")
    parser.add_argument("--all-rates", action="store_true",
                        help="keep climbing after the first failing step")
    parser.add_argument("--p99-limit-ms", type=float, default=100.0)
    parser.add_argument("--loop-hz", type=float, default=1000.0,
                        help="the robots' control-loop rate in the latency runs")
    parser.add_argument("--start-delay-ms", type=float, default=1000.0,
                        help="after a robot sees all others, before its first rule")
    parser.add_argument("--drain-s", type=float, default=3.0)
    parser.add_argument("--rss-minutes", type=float, default=0.0, help="0: no long RSS run")
    parser.add_argument("--rss-rate", type=float, default=50.0, help="rules/s per robot")
    parser.add_argument("--rss-loop-hz", type=float, default=100.0)
    parser.add_argument("--rss-interval", type=float, default=5.0)
    parser.add_argument("--rss-warmup-s", type=float, default=60.0)
    parser.add_argument("--skip-latency", action="store_true", help="only the RSS run")
    parser.add_argument("--summarize-rss", nargs="+", metavar="CSV",
                        help="only print the summary of RSS CSVs written earlier")
    parser.add_argument("--security-compare", action="store_true",
                        help="only rule sharing with DDS Security off vs on, alternating, "
                             "--repeats times each, for every --robots and --rate")
    parser.add_argument("--repeats", type=int, default=3, help="runs per side (--security-compare)")
    parser.add_argument("--make-security", default="scripts/make-swarm-security.sh",
                        help="the script that makes the identities (--security-compare)")
    parser.add_argument("--out", default="runs/bench_transport")
    args = parser.parse_args()
    if args.summarize_rss:
        summarize_rss_files(args.summarize_rss, args.rss_warmup_s)
        return 0
    if not os.environ.get("SWARM_IN_PRIVATE_NETNS"):
        print("transport_bench: run inside scripts/in-private-netns.sh "
              "(scripts/bench_transport.sh)", file=sys.stderr)
        return 2
    robot_counts = [int(x) for x in args.robots.split(",") if x]
    rates = sorted(float(x) if "." in x else int(x) for x in args.rate.split(",") if x)
    if not robot_counts or min(robot_counts) < 2 or not rates or min(rates) <= 0:
        print("transport_bench: --robots needs counts >= 2 and --rate positive rates",
              file=sys.stderr)
        return 2
    os.makedirs(args.out, exist_ok=True)
    results_path = os.path.join(args.out, "results.jsonl")
    results = open(results_path, "w")
    domains = iter(DOMAINS * 100)

    def emit(result):
        line = json.dumps(result, sort_keys=True)
        print(line, flush=True)
        results.write(line + "\n")
        results.flush()

    print(f"# transport bench: {os.cpu_count()} cores, load average {loadavg()}, "
          f"profile {args.participant_profile}", flush=True)
    if not args.skip_latency:
        print(f"# latency runs: control loop {args.loop_hz:g} Hz, rates {rates} rules/s per "
              f"robot, {args.seconds:g} s of publishing per step", flush=True)
    if args.rss_minutes > 0:
        print(f"# RSS run: {args.rss_minutes:g} min, control loop {args.rss_loop_hz:g} Hz, "
              f"{args.rss_rate:g} rules/s per robot against rules off", flush=True)
    if args.security_compare:
        if args.repeats < 1:
            print("transport_bench: --repeats must be >= 1", file=sys.stderr)
            return 2
        print(f"# security off vs on: robots {robot_counts}, rates {rates} rules/s per robot, "
              f"{args.seconds:g} s each, {args.repeats} repeats per side", flush=True)
        run_security_compare(args, robot_counts, rates, domains, emit)
        results.close()
        print(f"\nresults: {results_path}")
        return 0
    rows = []
    sustained = {}
    floor_p99 = None
    if not args.skip_latency:
        floor = run_rules(args, 2, rates[0], next(domains), f"floor_n2_r{rates[0]}", args.seconds)
        floor_p99 = (floor.get("latency_us") or {}).get("p99")
        floor["role"] = "latency floor"
        emit(floor)
        rows.append(floor)
        for n in robot_counts:
            base = run_no_rules(args, n, next(domains), f"n{n}_no_rules", args.seconds)
            base["role"] = "rules off (RSS and CPU baseline)"
            emit(base)
            rows.append(base)
            best = None
            for rate in rates:
                r = run_rules(args, n, rate, next(domains), f"n{n}_r{rate}", args.seconds)
                if floor_p99 and (r.get("latency_us") or {}).get("p99"):
                    r["p99_ratio_vs_floor"] = round(r["latency_us"]["p99"] / floor_p99, 2)
                if base.get("rss_kib_end") and r.get("rss_kib_end"):
                    r["rss_ratio_vs_no_rules"] = round(
                        r["rss_kib_end"]["mean"] / base["rss_kib_end"]["mean"], 3)
                if base.get("cpu_percent_of_one_core") and r.get("cpu_percent_of_one_core"):
                    r["cpu_ratio_vs_no_rules"] = round(
                        r["cpu_percent_of_one_core"] / base["cpu_percent_of_one_core"], 2)
                emit(r)
                rows.append(r)
                if r["pass"]:
                    best = rate
                elif not args.all_rates:
                    break
            sustained[n] = best
            emit({"config": f"n{n}_sustained", "robots": n, "sustained_rate_per_robot": best,
                  "criterion": f"zero loss and p99 < {args.p99_limit_ms:g} ms",
                  "steps": rates})
        print_table(rows, floor_p99)
        print(f"\nlatency: the publisher's stamp just before publish_rule to take_rule in the "
              f"receiver's control loop, over every receipt. It includes the publisher's\n"
              f"communication thread picking the rule up (it polls at least every 1 ms; "
              f"publish_rule does not wake it), the DDS write and delivery, the receiver's\n"
              f"communication thread (wake-up, take, validation, conversion, queue push) and up "
              f"to one receiver loop period ({1000.0 / args.loop_hz:g} ms). CPU % robots: all "
              f"robot processes, 100 = one core; (others): the rest of the machine meanwhile\n"
              f"(/proc/stat minus the robots; the two are accounted differently, so about "
              f"+-15 around zero means idle). write failures: DataWriter::write returned false "
              f"(SwarmNode counts all three topics together).")
        print()
        for n, best in sustained.items():
            print(f"sustained rate, {n} robots: "
                  + (f"{best} rules/s per robot ({best * n * (n - 1)} deliveries/s)" if best
                     else f"none of {rates} passed")
                  + f" (zero loss, p99 < {args.p99_limit_ms:g} ms)")
    for n in robot_counts if args.rss_minutes > 0 else []:
        r = run_rss(args, n, [next(domains), next(domains)], f"rss_n{n}")
        emit(r)
        print()
        print(f"RSS over {args.rss_minutes:g} min, {n} robots, every {args.rss_interval:g} s; "
              f"rules group: {args.rss_rate:g} rules/s per robot, "
              f"{r['rules'].get('rules_received')} of {r['rules'].get('expected_deliveries')} "
              f"deliveries received")
        print_rss_table({g: r[g]["per_robot"] for g in ("rules", "baseline")}, args.rss_warmup_s)
        print(f"end RSS ratio, rules at {args.rss_rate:g}/s vs rules off: "
              f"{r.get('rss_end_ratio_rules_vs_baseline')}")
    results.close()
    print(f"\nresults: {results_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
