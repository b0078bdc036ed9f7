// Mission files, the default mission and the serpentine lane order with row skipping.
//
// The lane order (coverageOrder) is orchard_map/coverage.hpp's, shared with the simulator.
#include "orchard_mission/mission.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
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

std::optional<Mission> deferLane(const Mission& mission, const OrchardMap& map,
                                 const TaskProgress& at, const Pose2& pose, std::string* why) {
  auto no = [&](const std::string& reason) -> std::optional<Mission> {
    if (why) *why = reason;
    return std::nullopt;
  };
  const auto& tasks = mission.tasks;
  if (at.finished || at.task_index >= tasks.size()) return no("the mission is finished");
  // The lane the tractor is heading for: the current lane before its rows, the lane a turn
  // leads into, the next lane after a go-to.
  std::size_t lane_task = tasks.size();
  const Task& cur = tasks[at.task_index];
  if (cur.type == TaskType::kLane) {
    if (at.along_rows > 0.0)
      return no("between the rows of " + cur.name + ": the only way out is through");
    lane_task = at.task_index;
  } else if (cur.type == TaskType::kTurn) {
    lane_task = cur.to_task;
  } else {
    for (std::size_t i = at.task_index + 1; i < tasks.size() && lane_task == tasks.size(); ++i)
      if (tasks[i].type == TaskType::kLane) lane_task = i;
    if (lane_task == tasks.size()) return no("no lane left after " + cur.name);
  }
  std::vector<Task> rest;
  for (std::size_t i = lane_task + 1; i < tasks.size(); ++i)
    if (tasks[i].type != TaskType::kTurn) rest.push_back(tasks[i]);
  if (rest.empty()) return no(tasks[lane_task].name + " is the last task: nothing to take first");
  rest.push_back(tasks[lane_task]);
  // Each lane from the end where the tractor is (the previous lane's exit, or the pose now).
  Point2 here(pose.x, pose.y);
  for (Task& t : rest) {
    if (t.type == TaskType::kGoTo) {
      here = Point2(t.goal.x, t.goal.y);
      continue;
    }
    const Lane& l = map.lanes()[t.lane];
    const Pose2 f = laneEntry(l, true, mission.lead_in), b = laneEntry(l, false, mission.lead_in);
    const bool forward = (Point2(f.x, f.y) - here).norm() <= (Point2(b.x, b.y) - here).norm();
    if (forward != t.forward) {
      for (Segment& sg : t.segments) sg = {l.length() - sg.to, l.length() - sg.from};
      std::reverse(t.segments.begin(), t.segments.end());
      t.forward = forward;
    }
    const Pose2 e = laneExit(l, t.forward, mission.lead_in);
    here = Point2(e.x, e.y);
  }
  Mission m;
  m.source = mission.source;
  m.tractor = mission.tractor;
  m.lead_in = mission.lead_in;
  Task start;
  start.type = TaskType::kGoTo;
  start.goal = pose;
  start.goal_has_heading = true;
  std::ostringstream n;
  n << std::fixed << std::setprecision(1) << "resume at (" << pose.x << ", " << pose.y << "), "
    << tasks[lane_task].name << " later";
  start.name = n.str();
  m.tasks.push_back(start);
  m.tasks.insert(m.tasks.end(), rest.begin(), rest.end());
  insertTurns(m, map);
  if (why) *why = tasks[lane_task].name + " deferred to the end";
  return m;
}

}  // namespace orchard_mission
