// Mission files, the default mission and the serpentine lane order with row skipping.
//
// coverageOrder() is the lane ordering that orchard_sim/src/route.cpp introduced (moved here
// so that the mission planner and the simulator share one implementation):
//  1. Lanes are grouped into blocks: consecutive lanes of map.lanes() (left to right across
//     parallel rows) that are parallel, share a row and span the same extent along the rows
//     (row ends within 1 m). Blocks of more than kMaxBlock lanes are split into chunks so the
//     exact ordering search stays small (2^12 * 12^2 steps).
//  2. Within a block the order is the Hamiltonian path (Held-Karp) minimising the lateral
//     headland distance, with a large penalty for consecutive lanes closer than 2R.
//  3. The first lane is the westernmost, driven from its south end; each next lane is entered
//     from the headland the previous one left into.
#include "orchard_mission/mission.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "orchard_common/data_file.hpp"
#include "orchard_common/geometry.hpp"

namespace orchard_mission {

using orchard_common::DataNode;
using orchard_map::Lane;
using orchard_map::OrchardMap;

const char* taskTypeName(TaskType t) {
  switch (t) {
    case TaskType::kLane:
      return "lane";
    case TaskType::kTurn:
      return "turn";
    case TaskType::kGoTo:
      return "goto";
  }
  return "?";
}

namespace {

constexpr std::size_t kMaxBlock = 12;
constexpr double kParallelCos = 0.9998;  // ~1 deg
constexpr double kOmegaPenalty = 1e4;    // m-equivalent cost of joining lanes closer than 2R

Point2 heading(double yaw) { return Point2(std::cos(yaw), std::sin(yaw)); }

bool parallel(const Lane& a, const Lane& b) {
  return std::abs(a.direction().dot(b.direction())) > kParallelCos;
}

double lateral(const Lane& l, const Point2& u) { return Point2(-u.y(), u.x()).dot(l.start); }

std::vector<std::vector<std::size_t>> makeBlocks(const OrchardMap& map) {
  const auto& lanes = map.lanes();
  std::vector<std::vector<std::size_t>> blocks;
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    bool join = false;
    if (!blocks.empty() && blocks.back().back() + 1 == i) {
      const Lane& prev = lanes[i - 1];
      const Lane& cur = lanes[i];
      const Point2 u = prev.direction();
      join = parallel(prev, cur) && prev.right_row == cur.left_row &&
             std::abs(u.dot(prev.start) - u.dot(cur.start)) < 1.0 &&
             std::abs(u.dot(prev.end) - u.dot(cur.end)) < 1.0;
    }
    if (join) {
      blocks.back().push_back(i);
    } else {
      blocks.push_back({i});
    }
  }
  std::vector<std::vector<std::size_t>> out;
  for (const auto& b : blocks) {
    const std::size_t chunks = (b.size() + kMaxBlock - 1) / kMaxBlock;
    std::size_t begin = 0;
    for (std::size_t c = 0; c < chunks; ++c) {
      const std::size_t end = (b.size() * (c + 1)) / chunks;
      out.emplace_back(b.begin() + static_cast<long>(begin), b.begin() + static_cast<long>(end));
      begin = end;
    }
  }
  return out;
}

// Held-Karp: order of n lanes minimising start_cost[first] + sum edge[i][j].
std::vector<std::size_t> bestOrder(const std::vector<double>& start_cost,
                                   const std::vector<std::vector<double>>& edge) {
  const std::size_t n = start_cost.size();
  const std::size_t full = (std::size_t{1} << n) - 1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::vector<std::vector<double>> dp(full + 1, std::vector<double>(n, kInf));
  std::vector<std::vector<int>> from(full + 1, std::vector<int>(n, -1));
  for (std::size_t i = 0; i < n; ++i) dp[std::size_t{1} << i][i] = start_cost[i];
  for (std::size_t mask = 1; mask <= full; ++mask) {
    for (std::size_t j = 0; j < n; ++j) {
      if (!(mask & (std::size_t{1} << j)) || dp[mask][j] == kInf) continue;
      for (std::size_t k = 0; k < n; ++k) {
        if (mask & (std::size_t{1} << k)) continue;
        const std::size_t next = mask | (std::size_t{1} << k);
        const double c = dp[mask][j] + edge[j][k];
        if (c < dp[next][k]) {
          dp[next][k] = c;
          from[next][k] = static_cast<int>(j);
        }
      }
    }
  }
  std::size_t last = 0;
  for (std::size_t j = 1; j < n; ++j) {
    if (dp[full][j] < dp[full][last]) last = j;
  }
  std::vector<std::size_t> order;
  std::size_t mask = full;
  int cur = static_cast<int>(last);
  while (cur >= 0) {
    order.push_back(static_cast<std::size_t>(cur));
    const int prev = from[mask][static_cast<std::size_t>(cur)];
    mask &= ~(std::size_t{1} << static_cast<std::size_t>(cur));
    cur = prev;
  }
  std::reverse(order.begin(), order.end());
  return order;
}

std::string laneTaskName(const Lane& l) { return "lane " + l.id; }

}  // namespace

Pose2 laneEntry(const Lane& l, bool forward, double lead_in) {
  const Point2 u = l.direction();
  const Point2 p = forward ? Point2(l.start - lead_in * u) : Point2(l.end + lead_in * u);
  return {p.x(), p.y(), forward ? std::atan2(u.y(), u.x()) : std::atan2(-u.y(), -u.x())};
}

Pose2 laneExit(const Lane& l, bool forward, double lead_in) {
  const Point2 u = l.direction();
  const Point2 p = forward ? Point2(l.end + lead_in * u) : Point2(l.start - lead_in * u);
  return {p.x(), p.y(), forward ? std::atan2(u.y(), u.x()) : std::atan2(-u.y(), -u.x())};
}

std::vector<LaneDrive> coverageOrder(const OrchardMap& map, double turning_radius) {
  if (!(turning_radius > 0.0)) throw std::invalid_argument("coverageOrder: turning_radius <= 0");
  std::vector<LaneDrive> drives;
  const auto& lanes = map.lanes();
  if (lanes.empty()) return drives;
  const double two_r = 2.0 * turning_radius;
  auto blocks = makeBlocks(map);
  auto west = [&](const std::vector<std::size_t>& b) {
    double x = std::numeric_limits<double>::infinity();
    for (std::size_t i : b) x = std::min(x, 0.5 * (lanes[i].start.x() + lanes[i].end.x()));
    return x;
  };
  std::stable_sort(blocks.begin(), blocks.end(),
                   [&](const auto& a, const auto& b) { return west(a) < west(b); });
  for (const auto& block : blocks) {
    const std::size_t n = block.size();
    const Point2 u = lanes[block.front()].direction();
    std::vector<double> c(n);
    for (std::size_t i = 0; i < n; ++i) c[i] = lateral(lanes[block[i]], u);
    auto cost = [&](double dc) {
      return std::abs(dc) + (std::abs(dc) < two_r - 1e-6 ? kOmegaPenalty : 0.0);
    };
    std::vector<double> start_cost(n, 0.0);
    if (drives.empty()) {
      std::size_t first = 0;
      for (std::size_t i = 1; i < n; ++i) {
        const Lane& a = lanes[block[i]];
        const Lane& b = lanes[block[first]];
        if (a.start.x() + a.end.x() < b.start.x() + b.end.x()) first = i;
      }
      std::fill(start_cost.begin(), start_cost.end(), std::numeric_limits<double>::infinity());
      start_cost[first] = 0.0;
    } else {
      const Lane& prev = lanes[drives.back().lane];
      const Point2 exit = laneExit(prev, drives.back().forward, 0.0).p();
      for (std::size_t i = 0; i < n; ++i) {
        const Lane& l = lanes[block[i]];
        start_cost[i] = parallel(prev, l) ? cost(c[i] - lateral(prev, u))
                                          : (exit - 0.5 * (l.start + l.end)).norm();
      }
    }
    std::vector<std::vector<double>> edge(n, std::vector<double>(n, 0.0));
    for (std::size_t i = 0; i < n; ++i) {
      for (std::size_t j = 0; j < n; ++j) edge[i][j] = cost(c[i] - c[j]);
    }
    const auto order = bestOrder(start_cost, edge);
    for (std::size_t k = 0; k < n; ++k) {
      const Lane& l = lanes[block[order[k]]];
      bool forward;
      if (drives.empty()) {
        forward = l.start.y() <= l.end.y();  // from the south end
      } else {
        const Lane& prev = lanes[drives.back().lane];
        const Pose2 exit = laneExit(prev, drives.back().forward, 0.0);
        forward = parallel(prev, l) ? heading(exit.yaw).dot(l.direction()) < 0.0
                                    : (exit.p() - l.start).norm() <= (exit.p() - l.end).norm();
      }
      drives.push_back({block[order[k]], forward});
    }
  }
  return drives;
}

bool Mission::toolWanted(const Task& t, const OrchardMap& map, double along) const {
  if (t.type != TaskType::kLane) return false;
  const Lane& l = map.lanes().at(t.lane);
  switch (t.tool_mode) {
    case Task::ToolMode::kNone:
      return false;
    case Task::ToolMode::kAuto:
      return along >= 0.0 && along <= l.length();
    case Task::ToolMode::kSegments:
      for (const auto& s : t.segments) {
        if (along >= s.from && along <= s.to) return true;
      }
      return false;
  }
  return false;
}

MissionProgress::MissionProgress(const Mission& mission, const OrchardMap& map,
                                 std::vector<double> task_start_s, double path_length)
    : mission_(mission), map_(map), starts_(std::move(task_start_s)), length_(path_length) {
  if (starts_.size() != mission.tasks.size() || !std::is_sorted(starts_.begin(), starts_.end())) {
    throw std::invalid_argument("MissionProgress: one sorted start per task needed");
  }
}

TaskProgress MissionProgress::at(double s) const {
  TaskProgress p;
  if (starts_.empty()) {
    p.finished = true;
    return p;
  }
  const auto it = std::upper_bound(starts_.begin(), starts_.end(), s);
  p.task_index = it == starts_.begin() ? 0 : static_cast<std::size_t>(it - starts_.begin()) - 1;
  p.task_s = s - starts_[p.task_index];
  const Task& t = mission_.tasks[p.task_index];
  if (t.type == TaskType::kLane) {
    p.along_rows = p.task_s - mission_.lead_in;
    p.tool_wanted = mission_.toolWanted(t, map_, p.along_rows);
  }
  p.finished = s >= length_ - 1e-9;
  return p;
}

namespace {

Task laneTask(const OrchardMap& map, std::size_t lane, bool forward) {
  Task t;
  t.type = TaskType::kLane;
  t.lane = lane;
  t.forward = forward;
  t.name = laneTaskName(map.lanes()[lane]);
  return t;
}

Task turnTask(const Mission& m, const OrchardMap& map, std::size_t from, std::size_t to) {
  Task t;
  t.type = TaskType::kTurn;
  t.from_task = from;
  t.to_task = to;
  auto end_name = [&](const Task& x) {
    if (x.type == TaskType::kLane) return map.lanes()[x.lane].id;
    std::ostringstream o;
    o << x.goal.x << " " << x.goal.y;
    return o.str();
  };
  t.name = "turn " + end_name(m.tasks[from]) + " -> " + end_name(m.tasks[to]);
  return t;
}

// Inserts a turn task between consecutive lane tasks that have none.
void insertTurns(Mission& m, const OrchardMap& map) {
  std::vector<Task> in = std::move(m.tasks);
  m.tasks.clear();
  for (std::size_t i = 0; i < in.size(); ++i) {
    if (in[i].type == TaskType::kTurn) {
      m.tasks.push_back(in[i]);  // placeholder, endpoints fixed below
      continue;
    }
    if (!m.tasks.empty() && m.tasks.back().type == TaskType::kLane &&
        in[i].type == TaskType::kLane) {
      m.tasks.push_back(Task{});
      m.tasks.back().type = TaskType::kTurn;
    }
    m.tasks.push_back(in[i]);
  }
  for (std::size_t i = 0; i < m.tasks.size(); ++i) {
    if (m.tasks[i].type != TaskType::kTurn) continue;
    m.tasks[i] = turnTask(m, map, i - 1, i + 1);
  }
}

void checkTractor(const TractorSpec& t, const DataNode& node) {
  if (t.rear_overhang >= t.length) node["rear_overhang"].fail("must be less than `length`");
  if (t.treatment_speed > t.max_speed) node["treatment_speed"].fail("must not exceed `max_speed`");
}

}  // namespace

std::size_t laneIndex(const OrchardMap& map, const std::string& a, const std::string& b) {
  const auto& lanes = map.lanes();
  for (std::size_t i = 0; i < lanes.size(); ++i) {
    const std::string& l = map.rows()[lanes[i].left_row].id;
    const std::string& r = map.rows()[lanes[i].right_row].id;
    if ((l == a && r == b) || (l == b && r == a)) return i;
  }
  throw std::out_of_range("no lane between rows " + a + " and " + b);
}

Mission defaultMission(const OrchardMap& map, const TractorSpec& tractor, double lead_in) {
  Mission m;
  m.source = "default mission of " + (map.source().empty() ? map.name() : map.source());
  m.tractor = tractor;
  m.lead_in = lead_in;
  for (const LaneDrive& d : coverageOrder(map, tractor.min_turning_radius)) {
    m.tasks.push_back(laneTask(map, d.lane, d.forward));
  }
  insertTurns(m, map);
  return m;
}

Mission loadMission(const DataNode& root, const OrchardMap& map) {
  if (!root.isMap()) root.fail("a mission must be a map with `tasks:` (and optional `tractor:`)");
  root.allowOnly({"tractor", "lead_in", "tasks"});
  Mission m;
  m.source = root.file();
  if (auto t = root.optional("tractor")) {
    t->allowOnly({"wheelbase", "min_turning_radius", "length", "width", "rear_overhang", "trailer",
                  "treatment_speed", "max_speed"});
    TractorSpec& s = m.tractor;
    if (auto v = t->optional("wheelbase")) s.wheelbase = v->asDouble(0.3, 10.0);
    if (auto v = t->optional("min_turning_radius")) s.min_turning_radius = v->asDouble(0.5, 50.0);
    if (auto v = t->optional("length")) s.length = v->asDouble(0.5, 30.0);
    if (auto v = t->optional("width")) s.width = v->asDouble(0.3, 10.0);
    if (auto v = t->optional("rear_overhang")) s.rear_overhang = v->asDouble(0.0, 20.0);
    if (auto v = t->optional("trailer")) s.trailer = v->asBool();
    if (auto v = t->optional("treatment_speed")) s.treatment_speed = v->asDouble(0.05, 10.0);
    if (auto v = t->optional("max_speed")) s.max_speed = v->asDouble(0.05, 15.0);
    checkTractor(s, *t);
  }
  if (auto v = root.optional("lead_in")) m.lead_in = v->asDouble(0.0, 50.0);
  const DataNode tasks = root["tasks"];
  const std::size_t n = tasks.size(1);
  for (std::size_t i = 0; i < n; ++i) {
    const DataNode t = tasks.at(i);
    if (!t.isMap())
      t.fail("a task must be a map: {lane: X|Y, ...}, {turn: headland} or {goto: [x, y]}");
    const int kinds = (t.has("lane") ? 1 : 0) + (t.has("turn") ? 1 : 0) + (t.has("goto") ? 1 : 0);
    if (kinds != 1) t.fail("a task needs exactly one of `lane`, `turn`, `goto`");
    Task task;
    if (t.has("lane")) {
      t.allowOnly({"lane", "direction", "spray", "tool"});
      const DataNode ln = t["lane"];
      const std::string id = ln.asString();
      const auto bar = id.find('|');
      if (bar == std::string::npos || bar == 0 || bar + 1 == id.size()) {
        ln.fail("must name two adjacent rows as X|Y");
      }
      const std::string a = id.substr(0, bar), b = id.substr(bar + 1);
      for (const std::string& r : {a, b}) {
        if (!map.rowIndex(r)) ln.fail("row `" + r + "` is not in the map " + map.name());
      }
      std::size_t lane = 0;
      try {
        lane = laneIndex(map, a, b);
      } catch (const std::out_of_range&) {
        ln.fail("rows " + a + " and " + b + " are not adjacent parallel rows (no lane between)");
      }
      const Lane& l = map.lanes()[lane];
      bool forward = l.start.y() <= l.end.y();
      if (auto d = t.optional("direction")) {
        const std::string dir = d->asString();
        Point2 want;
        if (dir == "north") {
          want = {0, 1};
        } else if (dir == "south") {
          want = {0, -1};
        } else if (dir == "east") {
          want = {1, 0};
        } else if (dir == "west") {
          want = {-1, 0};
        } else {
          d->fail("must be north, south, east or west");
        }
        const double c = want.dot(l.direction());
        if (std::abs(c) < std::cos(M_PI / 4.0)) {
          d->fail("lane " + l.id + " does not run " + dir + " (more than 45 deg off)");
        }
        forward = c > 0.0;
      }
      task = laneTask(map, lane, forward);
      if (auto tool = t.optional("tool")) task.tool = tool->asString();
      if (auto sp = t.optional("spray")) {
        if (sp->isScalar()) {
          const std::string v = sp->asString();
          if (v == "auto") {
            task.tool_mode = Task::ToolMode::kAuto;
          } else if (v == "none") {
            task.tool_mode = Task::ToolMode::kNone;
          } else {
            sp->fail("must be auto, none or a list of [from, to] segments (m from the lane entry)");
          }
        } else {
          task.tool_mode = Task::ToolMode::kSegments;
          const std::size_t k = sp->size(1);
          for (std::size_t j = 0; j < k; ++j) {
            const DataNode seg = sp->at(j);
            const auto v = seg.asDoubles(2, 2);
            if (v[0] < 0.0 || v[1] <= v[0] || v[1] > l.length() + 1e-6) {
              std::ostringstream o;
              o << "must be [from, to] with 0 <= from < to <= " << l.length()
                << " (lane length, m from the lane entry)";
              seg.fail(o.str());
            }
            task.segments.push_back({v[0], v[1]});
          }
        }
      }
    } else if (t.has("turn")) {
      t.allowOnly({"turn"});
      const DataNode tn = t["turn"];
      if (tn.asString() != "headland") tn.fail("must be `headland`");
      if (i == 0 || i + 1 == n || !tasks.at(i - 1).has("lane") || !tasks.at(i + 1).has("lane")) {
        tn.fail("a headland turn must stand between two lane tasks");
      }
      task.type = TaskType::kTurn;
    } else {
      t.allowOnly({"goto", "heading"});
      task.type = TaskType::kGoTo;
      const Point2 p = t["goto"].asPoint2();
      task.goal.x = p.x();
      task.goal.y = p.y();
      if (auto h = t.optional("heading")) {
        task.goal.yaw = orchard_common::wrapAngle(h->asDouble(-360.0, 360.0) * M_PI / 180.0);
        task.goal_has_heading = true;
      }
      std::ostringstream o;
      o << "goto " << p.x() << " " << p.y();
      task.name = o.str();
    }
    m.tasks.push_back(task);
  }
  insertTurns(m, map);
  return m;
}

Mission loadMissionFile(const std::string& path, const OrchardMap& map) {
  return loadMission(DataNode::loadFile(path), map);
}

Mission loadMissionString(const std::string& yaml, const std::string& source,
                          const OrchardMap& map) {
  return loadMission(DataNode::loadString(yaml, source), map);
}

}  // namespace orchard_mission
