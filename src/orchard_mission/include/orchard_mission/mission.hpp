// Mission files and the default mission (SPEC.md section 5, INTERFACES.md "Scenario file").
// A mission is the tractor/implement description plus an ordered list of tasks: drive a lane
// (between two adjacent rows, in a direction, with the segments where a tool is wanted),
// headland turns between lanes, and go-to-point transits. ROS-free; every error is an
// orchard_common::DataFileError naming file, field and value.
//
// The serpentine lane ordering with row skipping (coverageOrder) is orchard_map's
// (orchard_map/coverage.hpp), shared with the simulator's open-loop route.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "orchard_map/coverage.hpp"
#include "orchard_map/orchard_map.hpp"
#include "orchard_mission/path.hpp"

namespace orchard_common {
class DataNode;
}

namespace orchard_mission {

/// An interval along a lane, in m from the lane's ENTRY end (where the task starts driving).
struct Segment {
  double from = 0.0;
  double to = 0.0;
};

enum class TaskType { kLane, kTurn, kGoTo };
const char* taskTypeName(TaskType t);  ///< "lane", "turn", "goto"

struct Task {
  TaskType type = TaskType::kLane;
  std::string name;  ///< "lane d01|d02", "turn d01|d02 -> d03|d04", "goto 10.0 -20.0"
  // kLane:
  std::size_t lane = 0;  ///< index into OrchardMap::lanes()
  bool forward = true;   ///< driven from Lane::start to Lane::end
  /// Where `tool` is wanted: `auto` = along the whole rows' extent (the tool gate still
  /// restricts it to treatment areas listing the tool); explicit segments; or none.
  enum class ToolMode { kNone, kAuto, kSegments };
  ToolMode tool_mode = ToolMode::kAuto;
  std::string tool = "sprayer";
  std::vector<Segment> segments;
  // kTurn: lane tasks it joins (indices into Mission::tasks).
  std::size_t from_task = 0;
  std::size_t to_task = 0;
  // kGoTo:
  Pose2 goal;
  bool goal_has_heading = false;
};

struct Mission {
  std::string source;  ///< file (or "default mission of <map>")
  TractorSpec tractor;
  double lead_in = 4.0;  ///< m driven straight beyond the row ends before a turn
  std::vector<Task> tasks;
  /// True when lane task `t` wants its tool `along` m past the entry end of the rows (the
  /// lead-in excluded: 0 = first row end reached, lane length = last).
  bool toolWanted(const Task& t, const orchard_map::OrchardMap& map, double along) const;
};

/// Where the tractor is in the mission, from its progress s along the mission path.
struct TaskProgress {
  std::size_t task_index = 0;
  double task_s = 0.0;       ///< m since the task's start
  double along_rows = 0.0;   ///< lane tasks: m past the entry end of the rows (task_s - lead_in)
  bool tool_wanted = false;  ///< Mission::toolWanted at along_rows (lane tasks only)
  bool finished = false;     ///< s at the end of the path
};

/// Maps progress s on the mission path (Planner::missionPath) to the task.
class MissionProgress {
 public:
  /// task_start_s: from Planner::missionPath (one per task, sorted).
  MissionProgress(const Mission& mission, const orchard_map::OrchardMap& map,
                  std::vector<double> task_start_s, double path_length);
  TaskProgress at(double s) const;
  const Mission& mission() const { return mission_; }

 private:
  const Mission& mission_;
  const orchard_map::OrchardMap& map_;
  std::vector<double> starts_;
  double length_;
};

/// Serpentine coverage of every lane (orchard_map/coverage.hpp).
using orchard_map::coverageOrder;
using orchard_map::LaneDrive;

/// The default mission: coverageOrder() as lane tasks (tool `sprayer`, mode auto) joined by
/// headland turn tasks.
Mission defaultMission(const orchard_map::OrchardMap& map, const TractorSpec& tractor = {},
                       double lead_in = 4.0);

/// Parses a mission (see config/example_mission.yaml for the format). Lanes are checked
/// against the map (lane "X|Y" must be two adjacent rows of the map, in either order).
Mission loadMission(const orchard_common::DataNode& root, const orchard_map::OrchardMap& map);
Mission loadMissionFile(const std::string& path, const orchard_map::OrchardMap& map);
Mission loadMissionString(const std::string& yaml, const std::string& source,
                          const orchard_map::OrchardMap& map);

/// Index of the lane between rows a and b (either order), or throws std::out_of_range.
std::size_t laneIndex(const orchard_map::OrchardMap& map, const std::string& a,
                      const std::string& b);

/// "Take the next task and come back" (a stall's `next_task`): the rest of `mission` for a
/// tractor at `pose` (progress `at`) with the lane it is heading for deferred to the end: a go-to
/// task that starts at the pose, the tasks after that lane, then the lane, joined by headland
/// turns; every lane driven from the end where the tractor will be (its segments mirrored when
/// the direction flips). nullopt, with *why, when there is nothing to defer: between the rows
/// (the only way out is through), no lane ahead, or the lane is the last task.
std::optional<Mission> deferLane(const Mission& mission, const orchard_map::OrchardMap& map,
                                 const TaskProgress& at, const Pose2& pose,
                                 std::string* why = nullptr);

/// Entry / exit pose of a lane task: on the centre line, lead_in beyond the row ends.
Pose2 laneEntry(const orchard_map::Lane& lane, bool forward, double lead_in);
Pose2 laneExit(const orchard_map::Lane& lane, bool forward, double lead_in);

}  // namespace orchard_mission
