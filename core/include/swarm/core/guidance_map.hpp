// The robot's own map of what its range sensor has shown it this episode,
// and the way to its goal through that map: the guidance behind the goal
// bits of the navigation encoding (navigation_encoding.hpp). It is how a
// robot leaves a trap such as the U-shape without knowing the environment:
// it plans optimistically (cells it has not seen are free), drives, sees
// more, and plans again, the way D*-style planners on real robots do.
//
// The map: a square grid of Side x Side cells laid over the start and the
// goal of the episode (cell size at least `cell_size`, larger when start and
// goal are far apart). Each decision the scan is traced into it: the cells a
// ray passes lose one point of evidence, then the cell it ends in (a
// reading below the maximum range) gets `hit_evidence` (all rays' free
// cells first, so a ray grazing a wall does not erase the hit of its
// neighbour in the same scan). A cell with evidence is an obstacle;
// something that moves away (another robot, a moving obstacle) is cleared
// when rays pass through where it was. Readings that are not finite are
// skipped; readings beyond the maximum range count as the maximum range.
//
// Neighbouring rays' hits closer than `surface_join` are joined into one
// surface, so the gaps the scan's spacing leaves in a wall stay shut.
//
// An obstacle cell settles once it has been hit at `settled_hits` decisions
// since it was last free (or, having settled before, at its next hit: a
// wall's edge that a grazing ray cleared). Until then it is young: it
// costs `young_cost` and the cells within the robot's radius plus
// `clearance` of it `near_cost` (a settled cell's are blocked there, and
// near out to the comfort). A robot driving away ahead of the robot at a
// cell or more a decision (0.4 m/s for 0.2 m cells and two decisions a
// second, with settled_hits 2) leaves only young cells behind it, so it
// does not close a passage in the plan; a wall settles at its second
// sighting. (The face of something crossing the robot's view hits the
// same cells at two decisions when it is wider than its travel in one,
// and settles.)
//
// The way: A* from the goal's cell to the robot's (8-connected, octile
// heuristic), every cell passable at a cost: settled obstacle cells
// `obstacle_cost`, young ones `young_cost`, cells whose centre is within
// the robot's radius plus `clearance` of a settled obstacle
// `blocked_cost`, within the radius plus `comfort` `near_cost`, else 1;
// near and free cells cost `traffic_cost` more on a lane of movers the
// scans showed, and `lane_cost` more in a patroller's lane band that the
// caller gives (set_lanes); all times the step's length. So there is
// always a way, and it keeps away from walls where there is room. Within
// kSunkCells of the robot the blocked and near costs are sunk (the robot
// is already there), never the obstacle cells' cost. The guidance point
// is the farthest cell of the way, at most `lookahead` metres along it,
// that the robot sees in a straight line through no obstacle cell and no
// cell as dear as blocked_cost (so it drives the way's chords).
//
// Fixed memory (about 37 bytes a cell, 342 kB for 96 x 96), allocation-free.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <numbers>
#include <optional>
#include <string>

#include "swarm/core/navigation_encoding.hpp"

namespace swarm::core {

struct GuidanceSettings {
  bool enabled = true;
  double cell_size = 0.2;  // m, the smallest cell
  double margin = 2.0;     // m of map around the start and the goal
  double clearance = 0.2;  // m beyond the robot's radius: blocked_cost
  double comfort = 0.35;   // m beyond the robot's radius: near_cost
  double near_cost = 3.0;
  double blocked_cost = 200.0;
  double obstacle_cost = 400.0;
  // The guidance point: the farthest cell of the way, at most `lookahead`
  // m along it, that the robot sees in a straight line through no
  // obstacle cell and only cells cheaper than blocked_cost (so the robot
  // drives the way's chords, not its grid steps).
  double lookahead = 1.5;
  // Neighbouring rays' hits closer together than this (m) are one surface:
  // the cells between them are obstacles too (a gap the robot could not
  // pass anyway, which the scan's spacing would otherwise leave open).
  double surface_join = 0.6;
  // Keep the map from one episode to the next while the new start and goal
  // lie on it (the same arena): the robot remembers what it saw, and a trap
  // it found is planned around from the start of the next episode. Only
  // what was hit at `lasting_hits` decisions or more is kept: walls, not
  // the trails of other robots and moving obstacles.
  bool keep_map = true;
  std::uint8_t lasting_hits = 6;
  // Traffic: a cell hit by a reading of something coming at the robot
  // (integrate's `moving_sectors`, from scan_motion.hpp: a moving obstacle,
  // another robot) that is free again counts one passage; a cell with
  // `traffic_passages` or more costs `traffic_cost` more. Kept with the
  // map, so the robot learns the lanes of what moves and crosses them
  // instead of driving along them. Off: traffic_cost or passages 0.
  double traffic_cost = 4.0;
  std::uint8_t traffic_passages = 3;
  // A hit on a lane cell (one that the marks of a mover the caller tracks,
  // integrate's `mover_rays`, left free traffic_passages times or more)
  // settles only once it has been hit at `lane_settled_hits` decisions
  // since the cell was last free, and never at once for having settled
  // before: on a patroller's lane a face seen at two decisions (the
  // patroller while the tracker has lost it, a robot driving through) is
  // not a wall, and one cell settled in a channel four robot radii wide
  // closes it in the plan. Lane passages are counted from episode to
  // episode in memory but are not part of the kept map (KeptMap, the map
  // file): a loaded map starts without them. 0: off (settled_hits).
  std::uint8_t lane_settled_hits = 0;
  // Lanes: a cell whose centre lies in a band the caller gives (set_lanes:
  // the lanes of patrollers seen in several episodes, the segment their
  // centre runs on widened by the robot's and the mover's radii) costs
  // `lane_cost` more. So the way runs beside a patroller's lane that goes
  // along it, not in it where the patroller comes at the robot, and
  // crosses a lane on the short way. 0: off.
  double lane_cost = 0.0;

  // The last plan's way is followed until the robot is off it (then a new
  // plan at once), or an obstacle appeared on or next to it (a new plan at
  // most every replan_period s), or the map changed elsewhere (a new plan
  // at most every refresh_period s: a cleared cell may shorten the way).
  double replan_period = 1.0;
  double refresh_period = 4.0;
  std::uint8_t hit_evidence = 2;  // a hit sets this; a ray through takes one off
  // An obstacle cell hit at fewer than `settled_hits` decisions since it
  // was last free is young: it costs `young_cost`, and the cells within
  // the robot's radius plus clearance of it are near (not blocked). A
  // robot driving away ahead leaves young cells behind it and does not
  // close a passage in the plan; a wall settles at its second sighting.
  // 1: every hit settles at once.
  std::uint8_t settled_hits = 2;
  double young_cost = 30.0;
};

// nullopt when the settings are usable; otherwise what is wrong. Checked
// even when guidance is off (a configuration switched on later must work).
inline std::optional<std::string> validate_guidance(const GuidanceSettings& s) {
  const auto finite = [](double v) { return std::isfinite(v); };
  if (!finite(s.cell_size) || !(s.cell_size > 0.0))
    return std::string("guidance.cell_size must be a finite number > 0");
  if (!finite(s.margin) || !(s.margin >= 0.0))
    return std::string("guidance.margin must be a finite number >= 0");
  if (!finite(s.clearance) || !finite(s.comfort) || !(s.clearance >= 0.0) ||
      !(s.comfort >= s.clearance))
    return std::string("guidance.clearance and comfort must be finite, 0 <= clearance <= comfort");
  if (!finite(s.obstacle_cost) || !(s.near_cost >= 1.0) || !(s.blocked_cost >= s.near_cost) ||
      !(s.obstacle_cost >= s.blocked_cost))
    return std::string(
        "guidance costs must be finite, 1 <= near_cost <= blocked_cost <= obstacle_cost");
  if (!finite(s.lookahead) || !(s.lookahead > 0.0))
    return std::string("guidance.lookahead must be a finite number > 0");
  if (!finite(s.surface_join) || !(s.surface_join >= 0.0))
    return std::string("guidance.surface_join must be a finite number >= 0");
  if (!finite(s.replan_period) || !finite(s.refresh_period) || !(s.replan_period >= 0.0) ||
      !(s.refresh_period >= 0.0))
    return std::string("guidance.replan_period and refresh_period must be finite and >= 0");
  if (!finite(s.traffic_cost) || !(s.traffic_cost >= 0.0))
    return std::string("guidance.traffic_cost must be a finite number >= 0");
  if (!finite(s.lane_cost) || !(s.lane_cost >= 0.0))
    return std::string("guidance.lane_cost must be a finite number >= 0");
  if (s.settled_hits < 1 || !finite(s.young_cost) || !(s.young_cost >= 1.0) ||
      !(s.young_cost <= s.obstacle_cost))
    return std::string("guidance.settled_hits must be >= 1 and 1 <= young_cost <= obstacle_cost");
  if (s.hit_evidence < 1)
    return std::string("guidance.hit_evidence must be >= 1");
  return std::nullopt;
}

// Whether (x, y) lies on a Side x Side map of `cell` m cells whose cell 0
// has its corner at (origin_x, origin_y), at least `margin` from its edge.
template <std::size_t Side>
constexpr bool on_map(double origin_x, double origin_y, double cell, double x, double y,
                      double margin) noexcept {
  const double side = cell * static_cast<double>(Side);
  return x >= origin_x + margin && y >= origin_y + margin && x <= origin_x + side - margin &&
         y <= origin_y + side - margin;
}

// What a new episode keeps of a robot's map (GuidanceMap::start_episode):
// its geometry, and per cell the evidence, hit count and mover mark of the
// lasting obstacle cells (0 elsewhere) and the traffic count (with the
// passages that forgetting the other obstacle cells counts). Plain values,
// for saving a map (map_codec.hpp) and for copying it out of a control
// loop without allocating. Large (4 bytes a cell): allocate it once.
template <std::size_t Side = 96>
struct KeptMap {
  static constexpr std::size_t kSide = Side;
  static constexpr std::size_t kCells = Side * Side;
  bool laid = false;      // false: a map never laid out (nothing to keep)
  double origin_x = 0.0;  // m, world: the corner of cell 0
  double origin_y = 0.0;
  double cell_size = 0.0;     // m
  double robot_radius = 0.0;  // m the map's obstacles were inflated for
  std::array<std::uint8_t, kCells> evidence{};
  std::array<std::uint8_t, kCells> hit_count{};
  std::array<std::uint8_t, kCells> mover{};  // 1: the cell's hit was of something moving
  std::array<std::uint8_t, kCells> traffic{};

  // Whether a new episode of a robot of `radius` with its start or goal at
  // (x, y) keeps this map (GuidanceMap::start_episode's test, with
  // `settings.margin`).
  bool serves(double x, double y, double radius, const GuidanceSettings& settings) const noexcept {
    return laid && settings.keep_map && radius == robot_radius &&
           on_map<Side>(origin_x, origin_y, cell_size, x, y, 0.5 * settings.margin);
  }
};

// A band of cells that cost GuidanceSettings::lane_cost more: the cells
// whose centre is within `half_width` of the segment (ax, ay)-(bx, by).
struct LaneBand {
  double ax = 0.0;  // m, world
  double ay = 0.0;
  double bx = 0.0;
  double by = 0.0;
  double half_width = 0.0;  // m
};

template <std::size_t Side = 96>
class GuidanceMap {
 public:
  static constexpr std::size_t kMaxLaneBands = 8;
  static constexpr std::size_t kSide = Side;
  static constexpr std::size_t kCells = Side * Side;
  static constexpr int kMaxInflation = 8;  // cells: the comfort disc's radius is capped here
  static constexpr int kSunkCells = 3;     // cells around the robot whose cost is sunk (search)

  // A new episode: the map of the last one when keep_map is on, the robot
  // is the same size and the start and the goal lie on the map at least
  // half `margin` from its edge; otherwise an empty map over them.
  void start_episode(double start_x, double start_y, double goal_x, double goal_y,
                     double robot_radius, const GuidanceSettings& s) noexcept {
    const bool keep = s.keep_map && laid_ && robot_radius == robot_radius_ &&
                      inside(start_x, start_y, 0.5 * s.margin) &&
                      inside(goal_x, goal_y, 0.5 * s.margin);
    if (!keep) {
      reset(start_x, start_y, goal_x, goal_y, robot_radius, s);
      return;
    }
    settings_ = s;
    goal_x_ = goal_x;
    goal_y_ = goal_y;
    planned_ = false;
    way_blocked_ = false;
    // Forgotten cells lose their hit counts too (set_evidence).
    for (std::size_t cell = 0; cell < kCells; ++cell) {
      if (evidence_[cell] > 0 && hits_[cell] < s.lasting_hits)
        set_evidence(static_cast<int>(cell), 0);
      if (evidence_[cell] == 0) {
        settled_[cell] = 0;  // what moved, or what was not seen long enough
        mover_[cell] = 0;    // a tracked mover's mark on a free cell (integrate's mover_rays)
      }
    }
  }

  // An empty map over the start and the goal.
  void reset(double start_x, double start_y, double goal_x, double goal_y, double robot_radius,
             const GuidanceSettings& s) noexcept {
    const double extent =
        std::fmax(std::fabs(goal_x - start_x), std::fabs(goal_y - start_y)) + 2.0 * s.margin;
    const double cell = std::fmax(s.cell_size, extent / static_cast<double>(Side));
    lay_out(0.5 * (start_x + goal_x) - 0.5 * cell * static_cast<double>(Side),
            0.5 * (start_y + goal_y) - 0.5 * cell * static_cast<double>(Side), cell, robot_radius,
            s);
    goal_x_ = goal_x;
    goal_y_ = goal_y;
  }

  bool laid() const noexcept { return laid_; }

  // The lane bands (GuidanceSettings::lane_cost) from now on, in place of
  // those before; bands past kMaxLaneBands, or not finite, are left out.
  // The next guide() plans anew. Not part of the kept map.
  void set_lanes(const LaneBand* bands, std::size_t count) noexcept {
    lane_.fill(0);
    planned_ = false;
    if (!laid_)
      return;
    constexpr int side = static_cast<int>(Side);
    const auto column = [this](double x) {
      return std::clamp(static_cast<int>(std::floor((x - origin_x_) / cell_)), 0, side - 1);
    };
    const auto row = [this](double y) {
      return std::clamp(static_cast<int>(std::floor((y - origin_y_) / cell_)), 0, side - 1);
    };
    for (std::size_t i = 0; i < count && i < kMaxLaneBands; ++i) {
      const LaneBand& b = bands[i];
      if (!std::isfinite(b.ax) || !std::isfinite(b.ay) || !std::isfinite(b.bx) ||
          !std::isfinite(b.by) || !std::isfinite(b.half_width) || !(b.half_width > 0.0))
        continue;
      const double w = b.half_width;
      const int x0 = column(std::fmin(b.ax, b.bx) - w);
      const int x1 = column(std::fmax(b.ax, b.bx) + w);
      const int y0 = row(std::fmin(b.ay, b.by) - w);
      const int y1 = row(std::fmax(b.ay, b.by) + w);
      for (int cy = y0; cy <= y1; ++cy) {
        for (int cx = x0; cx <= x1; ++cx) {
          const int cell = cy * side + cx;
          if (segment_distance(centre_x(cell), centre_y(cell), b.ax, b.ay, b.bx, b.by) < w)
            lane_[static_cast<std::size_t>(cell)] = 1;
        }
      }
    }
  }
  // Whether the cell at (x, y) lies in a lane band (set_lanes).
  bool in_lane_band(double x, double y) const noexcept {
    const int cell = cell_index(x, y);
    return cell >= 0 && lane_[static_cast<std::size_t>(cell)] != 0;
  }

  // What a new episode would keep of the map (KeptMap), with this map's
  // lasting_hits. No allocation.
  void keep_into(KeptMap<Side>& out) const noexcept {
    out.laid = laid_;
    out.origin_x = laid_ ? origin_x_ : 0.0;
    out.origin_y = laid_ ? origin_y_ : 0.0;
    out.cell_size = laid_ ? cell_ : 0.0;
    out.robot_radius = laid_ ? robot_radius_ : 0.0;
    for (std::size_t c = 0; c < kCells; ++c) {
      const bool obstacle = laid_ && evidence_[c] > 0;
      const bool lasting = laid_ && lasting_cell(c);
      out.evidence[c] = lasting ? evidence_[c] : 0;
      out.hit_count[c] = lasting ? hits_[c] : 0;
      out.mover[c] = lasting && mover_[c] != 0 ? 1 : 0;
      // A forgotten cell that a mover's hit made counts its passage
      // (set_evidence), as start_episode would.
      const bool passage = obstacle && !lasting && mover_[c] != 0 && traffic_[c] < 255;
      out.traffic[c] = laid_ ? static_cast<std::uint8_t>(traffic_[c] + (passage ? 1 : 0)) : 0;
    }
  }

  // The map `kept` describes, as a new episode would keep it: laid out with
  // its geometry, its obstacle cells with their hit counts and mover marks
  // (settled when hit at settled_hits decisions or more, else young), its
  // traffic counts; `s` for the rest. The caller validated `kept`
  // (map_codec.hpp: laid, origin finite, cell size and radius > 0, a cell
  // with evidence has a hit count of at least s.lasting_hits).
  void restore(const KeptMap<Side>& kept, const GuidanceSettings& s) noexcept {
    lay_out(kept.origin_x, kept.origin_y, kept.cell_size, kept.robot_radius, s);
    goal_x_ = kept.origin_x + 0.5 * kept.cell_size * static_cast<double>(Side);
    goal_y_ = kept.origin_y + 0.5 * kept.cell_size * static_cast<double>(Side);
    for (std::size_t c = 0; c < kCells; ++c) {
      traffic_[c] = kept.traffic[c];
      if (kept.evidence[c] == 0)
        continue;
      evidence_[c] = kept.evidence[c];
      hits_[c] = kept.hit_count[c];
      mover_[c] = kept.mover[c];
      inflate(static_cast<int>(c), hits_[c] >= s.settled_hits ? kSettled : kYoung);
    }
    changes_ = 0;
  }

 private:
  // An empty map with this geometry.
  void lay_out(double origin_x, double origin_y, double cell, double robot_radius,
               const GuidanceSettings& s) noexcept {
    settings_ = s;
    laid_ = true;
    robot_radius_ = robot_radius;
    cell_ = cell;
    origin_x_ = origin_x;
    origin_y_ = origin_y;
    evidence_.fill(0);
    hits_.fill(0);
    traffic_.fill(0);
    lane_traffic_.fill(0);
    lane_.fill(0);
    mover_.fill(0);
    hit_scan_.fill(0);
    scan_ = 0;
    changes_ = 0;
    planned_changes_ = 0;
    planned_ = false;
    way_blocked_ = false;
    near_.fill(0);
    blocked_.fill(0);
    inflated_.fill(0);
    settled_.fill(0);
    // The discs of cells around an obstacle cell that inflation marks.
    disc_size_ = 0;
    const double near_radius = (robot_radius + s.comfort) / cell_;
    const double blocked_radius = (robot_radius + s.clearance) / cell_;
    for (int dy = -kMaxInflation; dy <= kMaxInflation; ++dy) {
      for (int dx = -kMaxInflation; dx <= kMaxInflation; ++dx) {
        const double d = std::hypot(static_cast<double>(dx), static_cast<double>(dy));
        if (d > near_radius)
          continue;
        disc_[disc_size_++] = {static_cast<std::int8_t>(dx), static_cast<std::int8_t>(dy),
                               d <= blocked_radius};
      }
    }
  }

 public:
  // Traces the scan of `o` (ranges from the robot's rim) into the map.
  // `moving_sectors` (bit s: sector s of navigation_encoding.hpp): the
  // sectors where something comes at the robot; their hits are of movers.
  // `mover_rays` (bit k: ray k): hits of moving things that the caller
  // tracks (mover_tracker.hpp); their rays clear the cells they pass, their
  // hits are not obstacles (only traffic: a passage once a ray finds the
  // cell free again). `young_rays` (bit k: ray k): hits of moving things
  // that stay obstacles but do not settle (young: dear, not walls), unless
  // their cell settled before (a wall next to the mover).
  void integrate(const NavigationObservation& o, std::uint32_t moving_sectors = 0,
                 std::uint32_t mover_rays = 0, std::uint32_t young_rays = 0) noexcept {
    if (!std::isfinite(o.x) || !std::isfinite(o.y) || !std::isfinite(o.heading) ||
        !std::isfinite(o.robot_radius) || !std::isfinite(o.max_range) || !(o.max_range > 0.0))
      return;
    // A cell's hits are counted once per scan (hits_: decisions, not rays).
    ++scan_;
    if (scan_ == 0) {
      hit_scan_.fill(0);
      scan_ = 1;
    }
    const std::size_t rays = o.rays < kMaxNavigationRays ? o.rays : kMaxNavigationRays;
    std::array<double, kMaxNavigationRays> hit_x{};
    std::array<double, kMaxNavigationRays> hit_y{};
    std::array<int, kMaxNavigationRays> hit_cell{};  // -1: none, or off the map
    std::array<bool, kMaxNavigationRays> hit_of{};
    // First every ray's free cells, in half-cell steps, short of its hit's cell.
    for (std::size_t k = 0; k < rays; ++k) {
      hit_cell[k] = -1;
      hit_of[k] = false;
      const double direction = o.heading + o.angle[k];
      if (std::isnan(o.range[k]) || !std::isfinite(direction))
        continue;  // no reading
      const bool hit = o.range[k] < o.max_range - 1e-6;
      const double length = std::fmin(o.max_range, std::fmax(0.0, o.range[k]));
      const double c = std::cos(direction);
      const double sn = std::sin(direction);
      const double rim_x = o.x + o.robot_radius * c;
      const double rim_y = o.y + o.robot_radius * sn;
      hit_x[k] = rim_x + length * c;
      hit_y[k] = rim_y + length * sn;
      hit_of[k] = hit;
      if (hit)
        hit_cell[k] = cell_index(hit_x[k], hit_y[k]);
      const int steps = static_cast<int>(length / (0.5 * cell_));
      int last = -1;
      for (int i = 0; i < steps; ++i) {
        const double t = 0.5 * cell_ * static_cast<double>(i);
        const int cell = cell_index(rim_x + t * c, rim_y + t * sn);
        if (cell < 0 || cell == last || cell == hit_cell[k])
          continue;
        last = cell;
        const auto at = static_cast<std::size_t>(cell);
        if (evidence_[at] > 0) {
          set_evidence(cell, static_cast<std::uint8_t>(evidence_[at] - 1));
        } else if (mover_[at] != 0) {  // a tracked mover was here: it passed
          count_passage(at);
        }
      }
      if (hit && ((mover_rays >> k) & 1U) != 0) {
        if (hit_cell[k] >= 0 && evidence_[static_cast<std::size_t>(hit_cell[k])] == 0)
          mover_[static_cast<std::size_t>(hit_cell[k])] = kTrackedMark;
        hit_cell[k] = -1;
        hit_of[k] = false;
      }
    }
    // Then the hits, and the surfaces between neighbouring hits (the rays
    // are in angle order, the last next to the first).
    for (std::size_t k = 0; k < rays; ++k) {
      if (hit_cell[k] < 0)
        continue;
      const bool young = ((young_rays >> k) & 1U) != 0;
      record_hit(hit_cell[k], young);
      if (((moving_sectors >> sector_of(o.angle[k])) & 1U) != 0)
        mover_[static_cast<std::size_t>(hit_cell[k])] = 1;
    }
    for (std::size_t k = 0; rays > 1 && k < rays; ++k) {
      const std::size_t next = (k + 1) % rays;
      if (!hit_of[k] || !hit_of[next])
        continue;
      const double dx = hit_x[next] - hit_x[k];
      const double dy = hit_y[next] - hit_y[k];
      const double gap = std::hypot(dx, dy);
      if (!(gap < settings_.surface_join))
        continue;
      // Between a mover's young hit and its neighbour the surface is young too.
      const bool young = (((young_rays >> k) | (young_rays >> next)) & 1U) != 0;
      const int steps = static_cast<int>(gap / (0.5 * cell_));
      for (int i = 1; i < steps; ++i) {
        const double t = static_cast<double>(i) / static_cast<double>(steps);
        const int cell = cell_index(hit_x[k] + t * dx, hit_y[k] + t * dy);
        if (cell >= 0)
          record_hit(cell, young);
      }
    }
  }

  // The way from (x, y) to the goal through the map; nullopt when the robot
  // is off the map (then it seeks the goal directly).
  // `time` (s) paces the plans (replan_period).
  std::optional<GuidancePoint> guide(double x, double y, double time) noexcept {
    const int robot_cell = cell_index(x, y);
    const int goal_cell = cell_index(goal_x_, goal_y_);
    guided_cell_ = -1;
    if (robot_cell < 0 || goal_cell < 0 || !std::isfinite(time))
      return std::nullopt;
    // The last plan serves a robot in any cell it closed (the parents lead
    // from there to the goal); off its marked way, the way from the robot's
    // cell is marked too, so an obstacle appearing on it is noticed.
    const bool on_plan = planned_ && closed_[static_cast<std::size_t>(robot_cell)] == stamp_;
    if (on_plan && way_[static_cast<std::size_t>(robot_cell)] != stamp_)
      mark_way(robot_cell, goal_cell);
    const double age = time - planned_time_;
    const bool stale = (way_blocked_ && age >= settings_.replan_period) ||
                       (changes_ != planned_changes_ && age >= settings_.refresh_period);
    if (!on_plan || stale) {
      planned_ = search(goal_cell, robot_cell);
      planned_changes_ = changes_;
      planned_time_ = time;
      way_blocked_ = false;
      ++plans_;
      if (!planned_)
        return std::nullopt;
      mark_way(robot_cell, goal_cell);
    }
    guided_cell_ = robot_cell;
    GuidancePoint g;
    // Walk the parents (towards the goal) for `lookahead` metres; the
    // guidance point is the farthest cell seen in a straight line.
    int cell = robot_cell;
    int seen = -1;
    double walked = 0.0;
    while (cell != goal_cell && walked < settings_.lookahead) {
      const std::uint8_t d = parent_[static_cast<std::size_t>(cell)];
      walked += (kSteps[d].dx != 0 && kSteps[d].dy != 0 ? std::numbers::sqrt2 : 1.0) * cell_;
      cell = neighbour(cell, d);
      if (cell < 0)
        break;
      if (seen < 0 || in_sight(x, y, centre_x(cell), centre_y(cell)))
        seen = cell;
    }
    // The goal itself when it is in sight at the end of the walk (or no
    // cell of the way was), else the farthest cell seen.
    const bool goal_seen = cell == goal_cell && in_sight(x, y, goal_x_, goal_y_);
    g.x = goal_seen || seen < 0 ? goal_x_ : centre_x(seen);
    g.y = goal_seen || seen < 0 ? goal_y_ : centre_y(seen);
    return g;
  }

  // The length in metres (not the cost) of the way that the last guide()
  // followed, from the robot's cell to the goal's; 0 when it gave none.
  double way_length() const noexcept {
    const int goal_cell = cell_index(goal_x_, goal_y_);
    if (guided_cell_ < 0 || goal_cell < 0)
      return 0.0;
    return way_metres(guided_cell_, goal_cell);
  }

  // The rays of `o` whose hit is on a lasting obstacle: a cell (the hit's,
  // or the next one along the ray) hit at `lasting_hits` decisions or more
  // since it was last free (bit k: ray k). Walls, not movers: the mover
  // tracker leaves them out (mover_tracker.hpp).
  std::uint32_t lasting_rays(const NavigationObservation& o) const noexcept {
    std::uint32_t rays = 0;
    if (!laid_ || !std::isfinite(o.x) || !std::isfinite(o.y) || !std::isfinite(o.heading))
      return rays;
    const std::size_t count = o.rays < kMaxNavigationRays ? o.rays : kMaxNavigationRays;
    for (std::size_t k = 0; k < count; ++k) {
      const double direction = o.heading + o.angle[k];
      if (!std::isfinite(o.range[k]) || !(o.range[k] < o.max_range - 1e-6) ||
          !std::isfinite(direction))
        continue;
      const double c = std::cos(direction);
      const double sn = std::sin(direction);
      for (const double beyond : {0.0, 0.5 * cell_}) {  // the hit's cell, or the next one
        const double reach = o.robot_radius + std::fmax(0.0, o.range[k]) + beyond;
        const int cell = cell_index(o.x + reach * c, o.y + reach * sn);
        if (cell >= 0 && lasting_cell(static_cast<std::size_t>(cell))) {
          rays |= std::uint32_t{1} << k;
          break;
        }
      }
    }
    return rays;
  }

  // Whether a wall comes within `reach` m of (x, y): a lasting obstacle cell
  // (settled, hit at `lasting_hits` decisions or more since it was last
  // free, not marked as a mover's), measured to the nearest point of its
  // square. Where a mover's centre cannot be (the lanes of
  // mover_tracker.hpp's keep_lanes_off).
  bool lasting_within(double x, double y, double reach) const noexcept {
    if (!laid_ || !std::isfinite(x) || !std::isfinite(y) || !(reach >= 0.0))
      return false;
    const double span = std::fmin(reach, static_cast<double>(kMaxInflation) * cell_);
    const int lo_x = static_cast<int>(std::floor((x - span - origin_x_) / cell_));
    const int hi_x = static_cast<int>(std::floor((x + span - origin_x_) / cell_));
    const int lo_y = static_cast<int>(std::floor((y - span - origin_y_) / cell_));
    const int hi_y = static_cast<int>(std::floor((y + span - origin_y_) / cell_));
    const int side = static_cast<int>(Side);
    for (int cy = std::max(lo_y, 0); cy <= std::min(hi_y, side - 1); ++cy) {
      for (int cx = std::max(lo_x, 0); cx <= std::min(hi_x, side - 1); ++cx) {
        const std::size_t c = static_cast<std::size_t>(cy) * Side + static_cast<std::size_t>(cx);
        if (!lasting_cell(c) || inflated_[c] != kSettled || mover_[c] != 0)
          continue;
        const double x0 = origin_x_ + static_cast<double>(cx) * cell_;
        const double y0 = origin_y_ + static_cast<double>(cy) * cell_;
        const double dx = x - std::clamp(x, x0, x0 + cell_);
        const double dy = y - std::clamp(y, y0, y0 + cell_);
        if (dx * dx + dy * dy < span * span)
          return true;
      }
    }
    return false;
  }

  // For tests and figures.
  bool obstacle_at(double x, double y) const noexcept {
    const int cell = cell_index(x, y);
    return cell >= 0 && evidence_[static_cast<std::size_t>(cell)] > 0;
  }
  // Whether the cell at (x, y) is a settled obstacle (see the file comment).
  bool settled_at(double x, double y) const noexcept {
    const int cell = cell_index(x, y);
    return cell >= 0 && inflated_[static_cast<std::size_t>(cell)] == kSettled;
  }
  double cell_size() const noexcept { return cell_; }
  // Decisions at which the cell at (x, y) was hit since it was last free.
  std::uint8_t hits_at(double x, double y) const noexcept {
    const int cell = cell_index(x, y);
    return cell >= 0 ? hits_[static_cast<std::size_t>(cell)] : std::uint8_t{0};
  }
  // Passages of movers the caller tracked at (x, y) (lane_settled_hits).
  std::uint8_t lane_traffic_at(double x, double y) const noexcept {
    const int cell = cell_index(x, y);
    return cell >= 0 ? lane_traffic_[static_cast<std::size_t>(cell)] : std::uint8_t{0};
  }
  // Passages of movers through the cell at (x, y) (traffic).
  std::uint8_t traffic_at(double x, double y) const noexcept {
    const int cell = cell_index(x, y);
    return cell >= 0 ? traffic_[static_cast<std::size_t>(cell)] : std::uint8_t{0};
  }
  // Plans made since construction (for benchmarks and tests).
  std::uint64_t plans() const noexcept { return plans_; }
  // The most cells one plan expanded.
  std::size_t most_expanded() const noexcept { return most_expanded_; }
  // Cells expanded by all plans.
  std::uint64_t expanded_total() const noexcept { return expanded_total_; }

 private:
  struct Step {
    int dx;
    int dy;
  };
  static constexpr std::array<Step, 8> kSteps{
      {{1, 0}, {1, 1}, {0, 1}, {-1, 1}, {-1, 0}, {-1, -1}, {0, -1}, {1, -1}}};
  struct DiscCell {
    std::int8_t dx;
    std::int8_t dy;
    bool blocked;  // a settled cell's blocked disc; a young cell's near one
  };

  bool inside(double x, double y, double margin) const noexcept {
    return on_map<Side>(origin_x_, origin_y_, cell_, x, y, margin);
  }

  int cell_index(double x, double y) const noexcept {
    const double cx = std::floor((x - origin_x_) / cell_);
    const double cy = std::floor((y - origin_y_) / cell_);
    if (!(cx >= 0.0) || !(cy >= 0.0) || cx >= static_cast<double>(Side) ||
        cy >= static_cast<double>(Side))
      return -1;
    return static_cast<int>(cy) * static_cast<int>(Side) + static_cast<int>(cx);
  }
  double centre_x(int cell) const noexcept {
    return origin_x_ + (static_cast<double>(cell % static_cast<int>(Side)) + 0.5) * cell_;
  }
  double centre_y(int cell) const noexcept {
    const int row = cell / static_cast<int>(Side);
    return origin_y_ + (static_cast<double>(row) + 0.5) * cell_;
  }
  // The neighbour of `cell` in direction d, or -1 off the map.
  static int neighbour(int cell, std::uint8_t d) noexcept {
    const int side = static_cast<int>(Side);
    const int nx = cell % side + kSteps[d].dx;
    const int ny = cell / side + kSteps[d].dy;
    if (nx < 0 || ny < 0 || nx >= side || ny >= side)
      return -1;
    return ny * side + nx;
  }

  // An obstacle cell hit at lasting_hits decisions or more since it was
  // last free: what a new episode keeps.
  bool lasting_cell(std::size_t c) const noexcept {
    return evidence_[c] > 0 && hits_[c] >= settings_.lasting_hits;
  }

  void record_hit(int cell, bool young = false) noexcept {
    const auto c = static_cast<std::size_t>(cell);
    set_evidence(cell, settings_.hit_evidence);
    if (hit_scan_[c] != scan_) {
      hit_scan_[c] = scan_;
      if (hits_[c] < 255)
        ++hits_[c];
    }
    // A cell that settled before settles again at once (a wall's edge that
    // a grazing ray cleared).
    const bool lane = settings_.lane_settled_hits > 0 && settings_.traffic_passages > 0 &&
                      lane_traffic_[c] >= settings_.traffic_passages;
    const bool settles = lane ? !young && hits_[c] >= settings_.lane_settled_hits
                              : settled_[c] != 0 || (!young && hits_[c] >= settings_.settled_hits);
    if (inflated_[c] != kSettled)
      inflate(cell, settles ? kSettled : kYoung);
  }

  void set_evidence(int cell, std::uint8_t value) noexcept {
    const auto c = static_cast<std::size_t>(cell);
    std::uint8_t& e = evidence_[c];
    const bool was = e > 0;
    e = value;
    const bool is = e > 0;
    if (was == is)
      return;
    ++changes_;
    if (is)
      return;      // record_hit inflates it
    hits_[c] = 0;  // a cell free again starts its count anew
    if (mover_[c] != 0)
      count_passage(c);
    inflate(cell, kFree);
  }

  // A mover's mark on cell c cleared: one more passage (traffic_), and one
  // more of a tracked mover's (lane_traffic_) for its mark kTrackedMark.
  void count_passage(std::size_t c) noexcept {
    if (traffic_[c] < 255)
      ++traffic_[c];
    if (mover_[c] == kTrackedMark && lane_traffic_[c] < 255)
      ++lane_traffic_[c];
    mover_[c] = 0;
  }

  static constexpr std::uint8_t kTrackedMark = 2;  // mover_: a tracked mover's mark

  // Inflation levels of a cell: free, a young obstacle, a settled one.
  static constexpr std::uint8_t kFree = 0;
  static constexpr std::uint8_t kYoung = 1;
  static constexpr std::uint8_t kSettled = 2;
  // Moves the cell's discs of blocked and near cells from its level to `to`.
  void inflate(int cell, std::uint8_t to) noexcept {
    const auto c = static_cast<std::size_t>(cell);
    const std::uint8_t from = inflated_[c];
    if (from == to)
      return;
    inflated_[c] = to;
    if (to == kSettled)
      settled_[c] = 1;
    ++changes_;
    const bool watch_way = to > from && planned_;
    const int side = static_cast<int>(Side);
    const int cx = cell % side;
    const int cy = cell / side;
    const auto near_of = [](const DiscCell& d, std::uint8_t level) {
      return level == kSettled || (level == kYoung && d.blocked) ? 1 : 0;
    };
    const auto blocked_of = [](const DiscCell& d, std::uint8_t level) {
      return level == kSettled && d.blocked ? 1 : 0;
    };
    for (std::size_t k = 0; k < disc_size_; ++k) {
      const int x = cx + disc_[k].dx;
      const int y = cy + disc_[k].dy;
      if (x < 0 || y < 0 || x >= side || y >= side)
        continue;
      const std::size_t index = static_cast<std::size_t>(y) * Side + static_cast<std::size_t>(x);
      const int near_change = near_of(disc_[k], to) - near_of(disc_[k], from);
      const int blocked_change = blocked_of(disc_[k], to) - blocked_of(disc_[k], from);
      near_[index] = static_cast<std::uint16_t>(near_[index] + near_change);
      blocked_[index] = static_cast<std::uint16_t>(blocked_[index] + blocked_change);
      if (watch_way && (near_change > 0 || blocked_change > 0) && way_[index] == stamp_)
        way_blocked_ = true;
    }
  }

  float cell_cost(std::size_t cell) const noexcept {
    if (evidence_[cell] > 0)
      return static_cast<float>(inflated_[cell] == kSettled ? settings_.obstacle_cost
                                                            : settings_.young_cost);
    if (blocked_[cell] > 0)
      return static_cast<float>(settings_.blocked_cost);
    const float traffic =
        (traffic_[cell] >= settings_.traffic_passages && settings_.traffic_passages > 0
             ? static_cast<float>(settings_.traffic_cost)
             : 0.0F) +
        (lane_[cell] != 0 ? static_cast<float>(settings_.lane_cost) : 0.0F);
    if (near_[cell] > 0)
      return static_cast<float>(settings_.near_cost) + traffic;
    return 1.0F + traffic;
  }

  // Whether the segment crosses no obstacle cell and only cells cheaper
  // than blocked_cost.
  bool in_sight(double x0, double y0, double x1, double y1) const noexcept {
    const double length = std::hypot(x1 - x0, y1 - y0);
    const int steps = static_cast<int>(length / (0.5 * cell_)) + 1;
    for (int i = 1; i <= steps; ++i) {
      const double t = static_cast<double>(i) / static_cast<double>(steps);
      const int cell = cell_index(x0 + t * (x1 - x0), y0 + t * (y1 - y0));
      if (cell < 0 || evidence_[static_cast<std::size_t>(cell)] > 0 ||
          static_cast<double>(cell_cost(static_cast<std::size_t>(cell))) >= settings_.blocked_cost)
        return false;
    }
    return true;
  }

  float heuristic(int cell, int target) const noexcept {
    const int side = static_cast<int>(Side);
    const int dx = std::abs(cell % side - target % side);
    const int dy = std::abs(cell / side - target / side);
    const int lo = std::min(dx, dy);
    const int hi = std::max(dx, dy);
    return static_cast<float>(static_cast<double>(hi - lo) + std::numbers::sqrt2 * lo);
  }

  // A* from `from` (the goal) until `to` (the robot) is closed; the parents
  // then lead from `to` back to `from`.
  bool search(int from, int to) noexcept {
    ++stamp_;
    if (stamp_ == 0) {  // wrapped: forget every old search
      seen_.fill(0);
      closed_.fill(0);
      way_.fill(0);
      stamp_ = 1;
    }
    heap_size_ = 0;
    visit(from, 0.0F, 0, to);
    std::size_t expanded = 0;
    const int side = static_cast<int>(Side);
    const int robot_x = to % side;
    const int robot_y = to / side;
    while (heap_size_ > 0) {
      const int cell = pop();
      const auto c = static_cast<std::size_t>(cell);
      ++expanded;
      ++expanded_total_;
      if (expanded > most_expanded_)
        most_expanded_ = expanded;
      // Where the robot is, the cost of being near something is sunk: free
      // cells within kSunkCells of it cost 1, obstacle cells keep their
      // cost. Otherwise a robot next to a wall would pay the penalty on
      // every way, and the search (from the goal) would expand the whole
      // map before reaching it.
      const int ox = cell % side - robot_x;
      const int oy = cell / side - robot_y;
      const bool sunk = ox * ox + oy * oy <= kSunkCells * kSunkCells && evidence_[c] == 0;
      const float step_cost = sunk ? 1.0F : cell_cost(c);
      closed_[c] = stamp_;
      if (cell == to)
        return true;
      for (std::uint8_t d = 0; d < 8; ++d) {
        const int next = neighbour(cell, d);
        if (next < 0 || closed_[static_cast<std::size_t>(next)] == stamp_)
          continue;
        const float length =
            kSteps[d].dx != 0 && kSteps[d].dy != 0 ? static_cast<float>(std::numbers::sqrt2) : 1.0F;
        // The cost of the move is the cost of the cell entered when moving
        // from the robot towards the goal, i.e. of `cell` (the search runs
        // backwards from the goal).
        const float g = cost_[c] + length * step_cost;
        // Parent of `next`: the direction back to `cell`.
        visit(next, g, static_cast<std::uint8_t>((d + 4) % 8), to);
      }
    }
    return false;
  }

  void visit(int cell, float g, std::uint8_t parent, int target) noexcept {
    const auto c = static_cast<std::size_t>(cell);
    if (seen_[c] == stamp_) {
      if (g >= cost_[c])
        return;
      cost_[c] = g;
      parent_[c] = parent;
      key_[c] = g + heuristic(cell, target);
      sift_up(position_[c]);
      return;
    }
    seen_[c] = stamp_;
    cost_[c] = g;
    parent_[c] = parent;
    key_[c] = g + heuristic(cell, target);
    heap_[heap_size_] = static_cast<std::uint32_t>(cell);
    position_[c] = static_cast<std::uint32_t>(heap_size_);
    sift_up(heap_size_++);
  }

  int pop() noexcept {
    const std::uint32_t top = heap_[0];
    --heap_size_;
    if (heap_size_ > 0) {
      heap_[0] = heap_[heap_size_];
      position_[heap_[0]] = 0;
      sift_down(0);
    }
    return static_cast<int>(top);
  }

  void sift_up(std::size_t i) noexcept {
    const std::uint32_t item = heap_[i];
    while (i > 0) {
      const std::size_t up = (i - 1) / 2;
      if (!(key_[item] < key_[heap_[up]]))
        break;
      heap_[i] = heap_[up];
      position_[heap_[i]] = static_cast<std::uint32_t>(i);
      i = up;
    }
    heap_[i] = item;
    position_[item] = static_cast<std::uint32_t>(i);
  }

  void sift_down(std::size_t i) noexcept {
    const std::uint32_t item = heap_[i];
    for (;;) {
      std::size_t child = 2 * i + 1;
      if (child >= heap_size_)
        break;
      if (child + 1 < heap_size_ && key_[heap_[child + 1]] < key_[heap_[child]])
        ++child;
      if (!(key_[heap_[child]] < key_[item]))
        break;
      heap_[i] = heap_[child];
      position_[heap_[i]] = static_cast<std::uint32_t>(i);
      i = child;
    }
    heap_[i] = item;
    position_[item] = static_cast<std::uint32_t>(i);
  }

  // Marks the cells of the way from `from` to `goal` (the last search's),
  // up to the first cell already marked.
  void mark_way(int from, int goal) noexcept {
    int cell = from;
    for (std::size_t guard = 0; cell >= 0 && guard < kCells; ++guard) {
      if (cell != from && way_[static_cast<std::size_t>(cell)] == stamp_)
        break;
      way_[static_cast<std::size_t>(cell)] = stamp_;
      if (cell == goal)
        break;
      cell = neighbour(cell, parent_[static_cast<std::size_t>(cell)]);
    }
  }

  double way_metres(int from, int goal) const noexcept {
    double metres = 0.0;
    int cell = from;
    for (std::size_t guard = 0; cell != goal && cell >= 0 && guard < kCells; ++guard) {
      const std::uint8_t d = parent_[static_cast<std::size_t>(cell)];
      metres += (kSteps[d].dx != 0 && kSteps[d].dy != 0 ? std::numbers::sqrt2 : 1.0) * cell_;
      cell = neighbour(cell, d);
    }
    return metres;
  }

  GuidanceSettings settings_{};
  bool laid_ = false;
  double robot_radius_ = 0.0;
  double cell_ = 0.1;
  double origin_x_ = 0.0;
  double origin_y_ = 0.0;
  double goal_x_ = 0.0;
  double goal_y_ = 0.0;
  static constexpr std::size_t kDiscSide = 2 * static_cast<std::size_t>(kMaxInflation) + 1;
  std::array<DiscCell, kDiscSide * kDiscSide> disc_{};
  std::size_t disc_size_ = 0;
  std::array<std::uint8_t, kCells> evidence_{};
  // Decisions at which the cell was hit since it was last free (saturating),
  // and the scan that last counted one (hits are counted once per scan).
  std::array<std::uint8_t, kCells> hits_{};
  std::array<std::uint16_t, kCells> hit_scan_{};
  std::array<std::uint8_t, kCells> traffic_{};  // passages (cleared mover cells), saturating
  // 1: the cell's hit was of something moving; kTrackedMark: a free cell
  // where a mover the caller tracks was seen (integrate's mover_rays).
  std::array<std::uint8_t, kCells> mover_{};
  std::array<std::uint8_t, kCells> lane_traffic_{};  // passages of tracked movers (mover_rays)
  std::array<std::uint8_t, kCells> lane_{};          // 1: in a lane band (set_lanes)
  std::uint16_t scan_ = 0;
  std::array<std::uint16_t, kCells> near_{};
  std::array<std::uint16_t, kCells> blocked_{};
  std::array<std::uint8_t, kCells> inflated_{};  // kFree, kYoung or kSettled (its discs are in)
  std::array<std::uint8_t, kCells> settled_{};   // 1: the cell settled before (this episode)
  // A* (a search's cells are those whose seen_ is its stamp).
  std::array<float, kCells> cost_{};
  std::array<float, kCells> key_{};
  std::array<std::uint8_t, kCells> parent_{};
  std::array<std::uint16_t, kCells> seen_{};
  std::array<std::uint16_t, kCells> closed_{};
  std::array<std::uint16_t, kCells> way_{};  // the cells of the last plan's way
  std::array<std::uint32_t, kCells> heap_{};
  std::array<std::uint32_t, kCells> position_{};
  std::size_t heap_size_ = 0;
  std::uint16_t stamp_ = 0;
  int guided_cell_ = -1;       // the robot's cell at the last guide() that gave a way
  std::uint64_t changes_ = 0;  // obstacle cells appeared or cleared
  std::uint64_t planned_changes_ = 0;
  double planned_time_ = 0.0;
  bool planned_ = false;
  bool way_blocked_ = false;  // an obstacle appeared on or next to the way
  std::uint64_t plans_ = 0;
  std::size_t most_expanded_ = 0;
  std::uint64_t expanded_total_ = 0;
};

}  // namespace swarm::core
