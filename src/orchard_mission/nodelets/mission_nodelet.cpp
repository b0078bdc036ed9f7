// Thin nodelet of the mission level (orchard_mission cores): the mission (file or default),
// its planned path (OMPL), the rule tables and the mission supervisor, the path tracker and
// the tool gate, on a timer of the sim/bag clock. Messages in, messages out; the decisions
// are the cores'.
//
// Subscribes: localisation/odometry, localisation/supervisor, semantic/state,
// obstacle_grid/occupied (PointCloud2, map frame), watchdog/stop (while true: stop, sprayer
// off), mission/resume (std_msgs/Empty: an operator resolved a stall). Publishes: drive/command
// (orchard_msgs/DriveCommand), cmd_vel (geometry_msgs/Twist, legacy stacks),
// implement/sprayer (std_msgs/Bool, every tick), implement/sprayer_command (the same decision
// stamped, orchard_msgs/ToolCommand with ~tool_valid_for), mission/state, mission/path (latched),
// mission/avoidance_path, mission/driven_path, mission/heartbeat (for the watchdog),
// mission/marker (progress text for rviz), /diagnostics (ERROR with the reason on a stall).
// Parameters: see the README table "orchard_mission/Mission".
#include <diagnostic_updater/diagnostic_updater.h>
#include <geometry_msgs/Twist.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <nodelet/nodelet.h>
#include <orchard_msgs/DriveCommand.h>
#include <orchard_msgs/LocalisationSupervisorState.h>
#include <orchard_msgs/MissionState.h>
#include <orchard_msgs/SemanticIndicators.h>
#include <orchard_msgs/SemanticState.h>
#include <orchard_msgs/ToolCommand.h>
#include <ros/package.h>
#include <ros/ros.h>
#include <sensor_msgs/LaserScan.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Empty.h>
#include <std_msgs/Header.h>
#include <tf2/LinearMath/Quaternion.h>
#include <tf2/utils.h>
#include <tf2_geometry_msgs/tf2_geometry_msgs.h>
#include <visualization_msgs/Marker.h>

#include <cmath>
#include <condition_variable>
#include <iomanip>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <pluginlib/class_list_macros.hpp>
#include <sstream>
#include <thread>

#include "orchard_common/data_file.hpp"
#include "orchard_map/orchard_map.hpp"
#include "orchard_mission/mission.hpp"
#include "orchard_mission/mission_supervisor.hpp"
#include "orchard_mission/moving_obstacles.hpp"
#include "orchard_mission/obstacle_cells.hpp"
#include "orchard_mission/passing.hpp"
#include "orchard_mission/planner.hpp"
#include "orchard_mission/rules.hpp"
#include "orchard_mission/self_start.hpp"
#include "orchard_mission/tool_gate.hpp"
#include "orchard_mission/tracker.hpp"
#include "orchard_mission/watchdog.hpp"
#include "tool_command.hpp"

namespace orchard_mission {

namespace {

nav_msgs::Path toPathMsg(const Path& p, const std::string& frame, const ros::Time& stamp,
                         double spacing) {
  nav_msgs::Path out;
  out.header.frame_id = frame;
  out.header.stamp = stamp;
  double last = -1e9;
  for (const PathPoint& q : p.points) {
    if (q.s - last < spacing && &q != &p.points.back()) continue;
    last = q.s;
    geometry_msgs::PoseStamped ps;
    ps.header = out.header;
    ps.pose.position.x = q.x;
    ps.pose.position.y = q.y;
    tf2::Quaternion o;
    o.setRPY(0, 0, q.yaw);
    ps.pose.orientation = tf2::toMsg(o);
    out.poses.push_back(ps);
  }
  return out;
}

}  // namespace

class MissionNodelet : public nodelet::Nodelet {
 private:
  /// next_task: the rest of the mission with the lane ahead deferred, planned on the worker
  struct DeferJob {
    Mission mission;
    std::unique_ptr<ObstacleCells> cells;
    std::string why;  ///< deferLane's account
  };
  struct DeferResult {
    Mission mission;
    Path path;
    std::vector<double> starts;
    std::string stop, why;
  };

 public:
  ~MissionNodelet() override { stopWorker(); }

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("orchard_mission");
    updater_->add("mission", this, &MissionNodelet::diagnose);
    diag_timer_ = nh.createWallTimer(
        ros::WallDuration(1.0), [this](const ros::WallTimerEvent&) { updater_->force_update(); });
    // Safe outputs exist before anything can fail: a supervisor that cannot start says so and
    // commands stop, sprayer off.
    cmd_pub_ = nh.advertise<orchard_msgs::DriveCommand>("drive/command", 10);
    twist_pub_ = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    sprayer_pub_ = nh.advertise<std_msgs::Bool>("implement/sprayer", 10);
    tool_pub_ = nh.advertise<orchard_msgs::ToolCommand>("implement/sprayer_command", 10);
    state_pub_ = nh.advertise<orchard_msgs::MissionState>("mission/state", 10);
    heartbeat_pub_ = nh.advertise<std_msgs::Header>("mission/heartbeat", 10);
    path_pub_ = nh.advertise<nav_msgs::Path>("mission/path", 1, true);
    avoid_pub_ = nh.advertise<nav_msgs::Path>("mission/avoidance_path", 1, true);
    driven_pub_ = nh.advertise<nav_msgs::Path>("mission/driven_path", 1);
    marker_pub_ = nh.advertise<visualization_msgs::Marker>("mission/marker", 2);
    pnh.param<std::string>("map_frame", frame_, "map");
    pnh.param("rate", rate_, 20.0);
    pnh.param("input_timeout", input_timeout_, 0.5);
    pnh.param("use_semantic_state", use_semantic_, true);
    pnh.param("obstacle_max_age", obstacle_max_age_, 1.0);
    pnh.param("replan_interval", replan_interval_, 1.0);
    pnh.param("obstacle_lookahead", lookahead_, 12.0);
    pnh.param("shutdown_when_finished", shutdown_when_finished_, false);
    pnh.param("tool_valid_for", tool_valid_for_, 0.2);
    try {
      if (!(tool_valid_for_ > 0.0 && tool_valid_for_ <= 1.0))
        throw std::invalid_argument(
            "parameter ~tool_valid_for = " + std::to_string(tool_valid_for_) +
            " s: must be in (0, 1] (the valve's dead-man)");
      configure(pnh);
    } catch (const std::exception& e) {
      error_ = e.what();
      NODELET_ERROR_STREAM("mission supervisor not started (commanding stop): " << error_);
    }
    subs_.push_back(nh.subscribe("localisation/odometry", 20, &MissionNodelet::onPose, this));
    subs_.push_back(
        nh.subscribe("localisation/supervisor", 10, &MissionNodelet::onLocalisation, this));
    if (use_semantic_) {
      subs_.push_back(nh.subscribe("semantic/state", 10, &MissionNodelet::onSemantic, this));
      subs_.push_back(nh.subscribe("semantic/indicators", 10, &MissionNodelet::onIndicators, this));
    }
    subs_.push_back(nh.subscribe("obstacle_grid/occupied", 2, &MissionNodelet::onObstacles, this));
    subs_.push_back(nh.subscribe("watchdog/stop", 10, &MissionNodelet::onWatchdog, this));
    subs_.push_back(nh.subscribe("mission/resume", 2, &MissionNodelet::onResume, this));
    if (self_start_) {  // the alignment creep's own view: the laser and the wheel odometry
      subs_.push_back(nh.subscribe("scan", 5, &MissionNodelet::onScan, this));
      subs_.push_back(nh.subscribe("odom", 20, &MissionNodelet::onOdom, this));
    }
    timer_ =
        nh.createTimer(ros::Duration(1.0 / std::max(rate_, 1.0)), &MissionNodelet::onTimer, this);
  }

 private:
  void configure(ros::NodeHandle& pnh) {
    std::string map_file, mission_file, rules_file;
    if (!pnh.getParam("map_file", map_file) || map_file.empty())
      throw std::invalid_argument("parameter ~map_file is not set (path to a map YAML file)");
    map_ = std::make_shared<const orchard_map::OrchardMap>(
        orchard_map::OrchardMap::loadFile(map_file));
    pnh.param<std::string>("mission_file", mission_file, "");
    pnh.param<std::string>("rules_file", rules_file,
                           ros::package::getPath("orchard_mission") + "/config/mission_rules.yaml");
    TractorSpec tractor;
    pnh.param("trailer", tractor.trailer, false);
    mission_ = mission_file.empty() ? defaultMission(*map_, tractor)
                                    : loadMissionFile(mission_file, *map_);
    Rules rules = Rules::loadFile(rules_file);
    if (!rules.stall())
      throw std::invalid_argument(rules_file +
                                  ": no `stall:` block (a stall must never be sat out silently)");
    std::string automaton_file;
    pnh.param<std::string>(
        "automaton_file", automaton_file,
        ros::package::getPath("orchard_mission") + "/config/mission_automaton.yaml");
    MissionAutomaton automaton = MissionAutomaton::loadFile(automaton_file);
    // The rules must cover every mode the localisation supervisor can report: the modes of
    // its automaton file, and `initialising` (before its first pose).
    std::string loc_file;
    pnh.param<std::string>(
        "localisation_supervisor_file", loc_file,
        ros::package::getPath("orchard_localisation") + "/config/localisation_supervisor.yaml");
    std::vector<std::string> modes{orchard_msgs::LocalisationSupervisorState::MODE_INITIALISING};
    const orchard_common::DataNode loc = orchard_common::DataNode::loadFile(loc_file);
    for (std::size_t i = 0; i < loc["modes"].size(1); ++i)
      modes.push_back(loc["modes"].at(i)["name"].asString());
    rules.requireModes(modes);
    // Speed cap: stop within what the sensors see, before a walker coming head on (README).
    double sensing_range = 8.0, deceleration = 0.8, reaction = 0.6, walker = 1.4, margin = 0.5;
    pnh.param("sensing_range", sensing_range, sensing_range);
    pnh.param("deceleration", deceleration, deceleration);
    pnh.param("reaction_time", reaction, reaction);
    pnh.param("walker_speed", walker, walker);
    pnh.param("stop_margin", margin, margin);
    double laser_x = 1.9;
    pnh.param("sensor_x", laser_x, laser_x);
    scan_.mount_x = laser_x;
    self_start_ = rules.selfStart();
    SupervisorParams sp;
    const double ahead = sensing_range - (Footprint::of(mission_.tractor).front - laser_x);
    sp.speed_cap = sensingSpeedLimit(ahead, deceleration, reaction, walker, margin);
    NODELET_INFO_STREAM("mission supervisor: speed cap "
                        << sp.speed_cap << " m/s (stops within " << ahead
                        << " m ahead of the front, walker " << walker << " m/s)");
    supervisor_ =
        std::make_unique<MissionSupervisor>(rules, std::move(automaton), mission_.tractor, sp);
    // The geofence the watchdog enforces (one file, config/watchdog.yaml): no planned path
    // leaves it, every corner of the footprint inside.
    std::string watchdog_config;
    pnh.param<std::string>("watchdog_config", watchdog_config,
                           ros::package::getPath("orchard_mission") + "/config/watchdog.yaml");
    const WatchdogConfig wc = WatchdogConfig::loadFile(watchdog_config);
    // ... and the mission's own guard inside it: off its path, the mission halts before its
    // stopping point would be beyond a fence halfway between the planner's and the
    // watchdog's, so that the stop (and the estimate's error) stays inside the watchdog's.
    if (wc.geofence) stop_fence_.emplace(*map_, 0.5 * (wc.plan_margin + wc.geofence_margin));
    deceleration_ = deceleration;
    reaction_ = reaction;
    pnh.param("fence_off_path", fence_off_path_, fence_off_path_);
    if (!(fence_off_path_ > 0.0))
      throw std::invalid_argument("parameter ~fence_off_path = " + std::to_string(fence_off_path_) +
                                  " m: must be > 0");
    PlannerParams pp;
    pp.geofence_margin = wc.geofence ? wc.plan_margin : -1.0;
    planner_ = std::make_unique<Planner>(*map_, mission_.tractor, pp);
    ObstacleCellParams cp;
    pnh.param("obstacle_resolution", cp.resolution, cp.resolution);
    pnh.param("obstacle_z_min", cp.z_min, cp.z_min);
    pnh.param("obstacle_z_max", cp.z_max, cp.z_max);
    obstacles_ = std::make_unique<ObstacleCells>(*map_, cp);
    cell_params_ = cp;
    MovingObstacleParams mp;
    pnh.param("predict_moving", predict_moving_, true);
    pnh.param("canopy_sensing", use_canopy_, true);
    pnh.param("moving_horizon", mp.horizon, mp.horizon);
    pnh.param("moving_margin", mp.margin, mp.margin);
    pnh.param("moving_min_speed", mp.min_speed, mp.min_speed);
    moving_ = std::make_unique<MovingObstacles>(mp);
    // Passing what stands beside the path (rules `passing:`): the room a person slower than the
    // tracker's moving threshold covers while this tractor reacts and brakes.
    if (rules.passing()) {
      passing_ = *rules.passing();
      passing_->step_speed = mp.min_speed;
      passing_->reaction = reaction;
      passing_->deceleration = deceleration;
      passing_->validate();
      obstacles_->setMargin(passing_->clearance(passing_->min_speed));
      NODELET_INFO_STREAM("mission supervisor: an obstacle closer than "
                          << obstacles_->margin() << " m to the footprint is in the way; passed at "
                          << passing_->speedFor(0.5) << " m/s with 0.5 m, "
                          << passing_->speedFor(1.0) << " m/s with 1 m");
    }
    planner_->setObstacles(obstacles_.get());
    worker_planner_ = std::make_unique<Planner>(*map_, mission_.tractor, pp);
    gate_ = std::make_unique<ToolGate>(*map_);
    tracker_ = std::make_unique<PathTracker>(mission_.tractor);
    const ros::WallTime t0 = ros::WallTime::now();
    // The plannable part: a task that cannot be planned (a turn that does not fit inside the
    // geofence) ends the mission there -- it drives what it can, then halts and reports.
    mission_path_ = planner_->missionPath(mission_, &task_start_s_, &unplannable_);
    if (!unplannable_.empty()) {
      if (task_start_s_.empty()) throw std::runtime_error(unplannable_);
      NODELET_ERROR_STREAM("mission supervisor: " << unplannable_ << ": the mission stops after "
                                                  << task_start_s_.size() << " of "
                                                  << mission_.tasks.size() << " tasks");
      mission_.tasks.resize(task_start_s_.size());
    }
    NODELET_INFO_STREAM("mission " << mission_.source << ": " << mission_.tasks.size() << " tasks, "
                                   << mission_path_.length() << " m planned in "
                                   << (ros::WallTime::now() - t0).toSec() << " s");
    tracker_->setPath(mission_path_);
    progress_ =
        std::make_unique<MissionProgress>(mission_, *map_, task_start_s_, mission_path_.length());
    path_pub_.publish(toPathMsg(mission_path_, frame_, ros::Time::now(), 0.5));
    worker_ = std::thread(&MissionNodelet::planWorker, this);
  }

  // --- inputs ---------------------------------------------------------------------------
  void onPose(const nav_msgs::Odometry::ConstPtr& m) {
    pose_ = Pose2{m->pose.pose.position.x, m->pose.pose.position.y,
                  tf2::getYaw(m->pose.pose.orientation)};
    speed_ = m->twist.twist.linear.x;
    position_sigma_ =
        std::sqrt(std::max(0.0, std::max(m->pose.covariance[0], m->pose.covariance[7])));
    pose_stamp_ = m->header.stamp.toSec();
    have_pose_ = true;
    if (driven_.poses.empty() || std::hypot(pose_.x - driven_.poses.back().pose.position.x,
                                            pose_.y - driven_.poses.back().pose.position.y) > 0.5) {
      geometry_msgs::PoseStamped ps;
      ps.header = m->header;
      ps.pose = m->pose.pose;
      driven_.poses.push_back(ps);
    }
  }
  void onLocalisation(const orchard_msgs::LocalisationSupervisorState::ConstPtr& m) {
    localisation_mode_ = m->mode;
    localisation_stamp_ = m->header.stamp.toSec();
  }
  void onSemantic(const orchard_msgs::SemanticState::ConstPtr& m) {
    // map_state 0: the observer has no localisation pose yet (self-start), the map unchecked
    if (m->state < 1 || m->state > orchard_map::kNumLabels ||
        m->map_state > orchard_map::kNumLabels)
      return;
    detected_ = static_cast<Label>(m->state);
    semantic_consistent_ = m->consistent && m->map_state != 0;
    semantic_stamp_ = m->header.stamp.toSec();
  }
  // The sensed tree walls (canopy-sensing sprayer, ToolGate): y_wall_start / y_wall_end.
  void onIndicators(const orchard_msgs::SemanticIndicators::ConstPtr& m) {
    double start = std::nan(""), end = std::nan("");
    for (std::size_t i = 0; i < m->names.size() && i < m->values.size(); ++i) {
      if (m->names[i] == "y_wall_start") start = m->values[i];
      if (m->names[i] == "y_wall_end") end = m->values[i];
    }
    canopy_start_ = start;
    canopy_end_ = end;
    canopy_stamp_ = m->header.stamp.toSec();
  }

  void onScan(const sensor_msgs::LaserScan::ConstPtr& m) {
    scan_.angle_min = m->angle_min;
    scan_.angle_increment = m->angle_increment;
    scan_.range_min = m->range_min;
    scan_.range_max = m->range_max;
    scan_.ranges = m->ranges;
    scan_stamp_ = m->header.stamp.toSec();
  }

  void onOdom(const nav_msgs::Odometry::ConstPtr& m) {
    const Point2 p(m->pose.pose.position.x, m->pose.pose.position.y);
    if (creeping_ && odom_last_) creep_driven_ += (p - *odom_last_).norm();
    odom_last_ = p;
  }

  // Self-start: no pose yet and the localiser initialising -> the alignment creep where safe
  // (SelfStart core); true when it decided this tick.
  bool selfStart(const ros::Time& now, double t) {
    if (!self_start_ || have_pose_ || t - localisation_stamp_ > input_timeout_ * 4 ||
        localisation_mode_ != orchard_msgs::LocalisationSupervisorState::MODE_INITIALISING)
      return false;
    const Footprint f = Footprint::of(mission_.tractor);
    SelfStartInput in;
    in.driven = creep_driven_;
    in.scan_fresh = t - scan_stamp_ <= input_timeout_;
    const double rest =
        std::max(0.0, self_start_->max_distance - creep_driven_) + self_start_->clear_ahead;
    in.corridor_free = in.scan_fresh && corridorFree(scan_, f.front, f.front + rest,
                                                     f.half_width + self_start_->side_margin);
    in.use_semantic = use_semantic_;
    in.semantic_fresh = use_semantic_ && t - semantic_stamp_ <= input_timeout_ * 2;
    in.semantic = detected_;
    const SelfStartDecision d = selfStartStep(*self_start_, in);
    creeping_ = d.speed > 0.0;
    if (d.kind != self_start_kind_) NODELET_INFO_STREAM("mission supervisor: " << d.status);
    self_start_kind_ = d.kind;
    self_start_status_ = d.status;
    publishCommand(now, d.speed, 0.0, !creeping_);
    publishTool(now, false, d.status);
    orchard_msgs::MissionState st;
    st.header.stamp = now;
    st.mode = "initialising";
    st.task = d.status;
    st.max_speed = self_start_->speed;
    st.obstacle_behaviour = orchard_msgs::MissionState::OBSTACLE_HALT;
    st.path_status = orchard_msgs::MissionState::PATH_NONE;
    state_pub_.publish(st);
    mode_ = st.mode;
    return true;
  }

  // The operator resolved a stall (or wants the count restarted).
  void onResume(const std_msgs::Empty::ConstPtr&) {
    resume_requested_ = true;
    NODELET_INFO("mission supervisor: resumed by the operator (/mission/resume)");
  }

  // Text above the tractor in rviz: task, progress, expected end, what blocks.
  void publishProgressMarker(const ros::Time& now, const orchard_msgs::MissionState& st) {
    visualization_msgs::Marker m;
    m.header.stamp = now;
    m.header.frame_id = "base_link";
    m.ns = "mission_progress";
    m.type = visualization_msgs::Marker::TEXT_VIEW_FACING;
    m.pose.position.z = 5.0;
    m.pose.orientation.w = 1.0;
    m.scale.z = 0.7;
    m.color.a = 1.0f;
    m.color.r = 1.0f;
    m.color.g = st.stalled ? 0.3f : 1.0f;
    m.color.b = st.stalled ? 0.3f : 1.0f;
    m.lifetime = ros::Duration(2.0);
    std::ostringstream o;
    o << std::fixed << std::setprecision(0) << st.mode << ": task " << st.tasks_done + 1 << "/"
      << st.tasks_total << " " << st.task << ", " << st.distance_done << "/" << st.distance_total
      << " m";
    if (st.expected_remaining >= 0.0f) o << ", " << st.expected_remaining / 60.0f << " min to go";
    if (!st.blocking_reason.empty())
      o << "\n" << st.blocking_reason;
    else if (!slowed_.empty())
      o << "\n" << slowed_;
    m.text = o.str();
    marker_pub_.publish(m);
  }

  void onWatchdog(const std_msgs::Bool::ConstPtr& m) {
    watchdog_stop_ = m->data;
    watchdog_stamp_ = ros::Time::now().toSec();
  }

  void publishTool(const ros::Time& now, bool on, const std::string& reason) {
    std_msgs::Bool b;
    b.data = on;
    sprayer_pub_.publish(b);
    tool_pub_.publish(sprayerCommand(now, on, tool_valid_for_, reason));
  }

  void onObstacles(const sensor_msgs::PointCloud2::ConstPtr& m) {
    if (!obstacles_) return;
    std::vector<Eigen::Vector3d> pts;
    pts.reserve(m->width * m->height);
    for (sensor_msgs::PointCloud2ConstIterator<float> x(*m, "x"), y(*m, "y"), z(*m, "z");
         x != x.end(); ++x, ++y, ++z)
      pts.emplace_back(*x, *y, *z);
    obstacles_->update(pts);
    obstacle_stamp_ = m->header.stamp.toSec();
    if (moving_) moving_->update(obstacle_stamp_, obstacles_->centres());
  }

  // --- the loop -------------------------------------------------------------------------
  void stopAll(const ros::Time& now, const std::string& why) {
    publishCommand(now, 0.0, last_steering_, true);
    publishTool(now, false, why);
    orchard_msgs::MissionState st;
    st.header.stamp = now;
    st.mode = "stopped";
    st.task = why;
    st.obstacle_behaviour = orchard_msgs::MissionState::OBSTACLE_HALT;
    st.path_status = orchard_msgs::MissionState::PATH_NONE;
    state_pub_.publish(st);
  }

  void publishCommand(const ros::Time& now, double speed, double steering, bool reduced_rpm) {
    orchard_msgs::DriveCommand c;
    c.header.stamp = now;
    c.header.frame_id = "base_link";
    c.speed = speed;
    c.steering_angle = steering;
    c.reduced_engine_rpm = reduced_rpm;
    cmd_pub_.publish(c);
    geometry_msgs::Twist tw;
    tw.linear.x = speed;
    tw.angular.z = speed * std::tan(steering) / wheelbase();
    twist_pub_.publish(tw);
    last_steering_ = steering;
  }

  /// Progress s on the tracker's path as s on the mission path: once an avoidance route was
  /// spliced in, the tracker's path is the route (mapped linearly onto the mission stretch it
  /// replaces) followed by the rest of the mission path.
  double toMission(double s) const {
    if (!spliced_) return s;
    return s < avoid_length_ ? avoid_from_s_ + (avoid_goal_s_ - avoid_from_s_) * s / avoid_length_
                             : avoid_goal_s_ + (s - avoid_length_);
  }
  double missionS() const { return toMission(tracker_->progress()); }
  double wheelbase() const {
    return mission_.tractor.wheelbase > 0 ? mission_.tractor.wheelbase : 1.9;
  }

  void onTimer(const ros::TimerEvent&) {
    const ros::Time now = ros::Time::now();
    std_msgs::Header hb;
    hb.stamp = now;
    // The watchdog: a later silence is expected (not after a halt at an unplannable task).
    hb.frame_id = finished_ && unplannable_.empty() ? "finished" : "";
    heartbeat_pub_.publish(hb);
    if (!error_.empty()) {
      stopAll(now, "not started: " + error_);
      return;
    }
    const double t = now.toSec();
    // The watchdog says stop (a lifeline silent, outside the geofence): obey while it says so.
    if (watchdog_stop_ && t - watchdog_stamp_ <= 0.5) {
      stopAll(now, "watchdog stop");
      return;
    }
    if (selfStart(now, t)) return;
    creeping_ = false;
    const bool pose_fresh = have_pose_ && t - pose_stamp_ <= input_timeout_;
    SupervisorInput in;
    in.stamp = t;
    const double s_mission = missionS();
    in.task_index = progress_->at(s_mission).task_index;
    in.task_name = mission_.tasks.empty() ? "" : mission_.tasks[in.task_index].name;
    in.task_type = mission_.tasks.empty() ? TaskType::kLane : mission_.tasks[in.task_index].type;
    in.finished = finished_;
    // The localisation's mode as it says (the rules cover each); no fresh pose or mode: lost.
    in.localisation_mode =
        pose_fresh && t - localisation_stamp_ <= input_timeout_ * 4 ? localisation_mode_ : "lost";
    in.map_state = have_pose_ ? map_->labelAt({pose_.x, pose_.y}) : Label::kOpenField;
    const bool semantic_fresh = use_semantic_ && t - semantic_stamp_ <= input_timeout_ * 2;
    if (semantic_fresh) {
      in.detected_state = detected_;
      in.semantic_consistent = semantic_consistent_;
    } else {
      // No semantic level: the map's state at the estimated pose (README).
      in.detected_state = in.map_state;
      in.semantic_consistent = !use_semantic_;
    }
    // Obstacles on the path ahead (unmapped ones; the grid's age bounded).
    ObstacleStatus obs;
    const bool obstacles_fresh = t - obstacle_stamp_ <= obstacle_max_age_;
    if (!obstacles_fresh && obstacles_) obstacles_->clear();
    const Path& current = tracker_->path();
    const double s_now = tracker_->progress();
    if (obstacles_->size() > 0) {
      if (const auto hit = planner_->firstCollision(current, s_now, s_now + lookahead_)) {
        obs.on_path = true;
        obs.distance = *hit - s_now;
        const PathPoint q = current.at(*hit);
        std::ostringstream w;
        w << std::fixed << std::setprecision(1) << "at (" << q.x << ", " << q.y << ")";
        obs.where = w.str();
      }
    }
    // The own course: the footprint swept along the steering commanded now for the stopping
    // distance (+ 0.5 m) -- tracking error on a tight route can bring an obstacle into it that
    // the planned path passes.
    if (pose_fresh && obstacles_->size() > 0 && !obs.on_path) {
      const double v = std::abs(speed_);
      const double reach = v * reaction_ + v * v / (2.0 * deceleration_) + 0.5;
      if (const auto hit =
              courseCollision(*obstacles_, pose_, std::tan(last_steering_) / wheelbase(), reach,
                              speed_ < -0.05, planner_->footprint())) {
        obs.on_path = true;
        obs.distance = *hit;
        obs.where = "on the tractor's own course";
      }
    }
    if (passing_ && pose_fresh) rememberBeside(t);
    if (passing_ && (obstacles_->size() > 0 || !beside_.empty())) {
      // what the sensors see sets the speed (what is in the way, closer than the cells' margin,
      // the path check above has found: assessPassing's blocked_s is within its stretch) ...
      PassingStatus ps = assessPassing(current, s_now, s_now + lookahead_, *obstacles_,
                                       planner_->footprint(), *passing_, kPassingStep);
      // ... and what they saw beside the tractor, and can no longer see, the speed only (at
      // least min_speed: a remembered cell is no evidence of anything in the way now)
      if (!beside_.empty()) {
        ObstacleCells mem(*map_, cell_params_);
        for (const auto& kv : beside_) mem.insert(kv.second.first);
        const PassingStatus pm = assessPassing(current, s_now, s_now + lookahead_, mem,
                                               planner_->footprint(), *passing_, kPassingStep);
        const double cap = pm.blocked_s ? passing_->min_speed : pm.speed_cap;
        if (cap < ps.speed_cap) {
          ps.speed_cap = cap;
          if (pm.clearance < ps.clearance) {
            ps.clearance = pm.clearance;
            ps.where = pm.where;
          }
        }
      }
      obs.pass_speed = ps.speed_cap;
      std::ostringstream w;
      w << std::fixed << std::setprecision(2) << ps.clearance << " m beside the footprint at ("
        << std::setprecision(1) << ps.where.x() << ", " << ps.where.y() << ")";
      obs.pass_what = w.str();
    }
    if (predict_moving_ && moving_ && obstacles_fresh && pose_fresh && !current.empty()) {
      // Would driving on (at the speed the rules allow, or faster if already) meet a mover?
      const YieldDecision yd = moving_->decide(current, s_now, std::max(speed_, last_rule_speed_),
                                               Footprint::of(mission_.tractor), t);
      obs.moving_conflict = yd.yield == Yield::kHalt;
      if (obs.moving_conflict && !yielding_) ++yields_;
      yielding_ = obs.moving_conflict;
    }
    // A plan round what blocks: for an obstacle on the path, or a stall's `replan`.
    // ... only where the rules allow a manoeuvre (a stall's replan only comes where they do)
    const bool may_avoid =
        supervisor_->rules()
            .evaluate(MissionSupervisor::taskState(in), in.map_state, in.detected_state,
                      in.semantic_consistent, in.localisation_mode,
                      mission_.tractor.treatment_speed, mission_.tractor.max_speed)
            .obstacle == ObstacleBehaviour::kAvoid;
    if (((obs.on_path && may_avoid) || replan_requested_) && !avoiding_ && pose_fresh) {
      // Avoidance planning (up to the planner's 50 ms) runs on a worker thread so that this
      // loop (and its heartbeat) keeps its rate; the latest result is used while fresh.
      std::lock_guard<std::mutex> lock(plan_mutex_);
      if (t - last_plan_ >= replan_interval_ && !plan_job_) {
        last_plan_ = t;
        // a stall's thorough plan (up to 2 s of the worker) at most every 5 s
        const bool thorough = replan_requested_ && t - last_thorough_ >= 5.0;
        if (thorough) last_thorough_ = t;
        plan_job_ = PlanJob{current,
                            s_now,
                            pose_,
                            std::make_unique<ObstacleCells>(*obstacles_),
                            t,
                            thorough,
                            MissionSupervisor::taskState(in)};
        plan_cv_.notify_one();
      }
      if (plan_result_ && t - plan_result_t_ <= 2.0 * replan_interval_ + 0.5)
        avoidance_ = plan_result_;
      else
        avoidance_.reset();
      obs.avoidance_found = avoidance_ && avoidance_->status == AvoidanceResult::Status::kAvoidance;
    }
    // The last lane's lead-out is run-out, no work: something standing on it beyond where the
    // rows are done (the footprint out of them) is no reason to stop in the rows -- drive to
    // there, and the mission is finished.
    if (obs.on_path && !finished_ && !avoiding_ && !mission_.tasks.empty() &&
        in.task_index + 1 == mission_.tasks.size() && in.task_type == TaskType::kLane) {
      const double done_at =
          map_->lanes()[mission_.tasks.back().lane].length() + planner_->footprint().rear;
      if (progress_->at(s_mission).along_rows >= done_at) {
        finished_ = true;
        finished_at_ = t;
        NODELET_INFO_STREAM("mission finished at t = " << t << " s: the last lane's rows are done, "
                                                       << "its lead-out blocked " << obs.where);
      } else if (progress_->at(toMission(s_now + obs.distance)).along_rows > done_at + 0.2) {
        obs.on_path = false;  // it stands beyond the end of the work
      }
    }
    in.finished = finished_;
    in.obstacle = obs;
    in.on_avoidance_path = avoiding_;
    in.progress = s_mission;
    in.operator_stop = !fence_reason_.empty();
    if (resume_requested_) supervisor_->resume(t);
    resume_requested_ = false;
    const SupervisorOutput out = supervisor_->step(in);
    replan_requested_ = out.replan_requested;
    if (out.stall.stalled && out.stall.count != stalls_reported_) {
      stalls_reported_ = out.stall.count;
      NODELET_ERROR_STREAM("mission supervisor: " << out.stall.reason);
    }
    stall_ = out.stall;
    if (out.defer_requested && defer_stall_ != out.stall.count) requestDeferral(t, s_mission);
    {
      std::optional<DeferResult> dr;
      {
        std::lock_guard<std::mutex> lock(plan_mutex_);
        dr.swap(defer_result_);
      }
      if (dr) applyDeferral(std::move(*dr), t, s_mission);
    }
    rate_estimate_.update(t, distance_before_ + s_mission);
    last_rule_speed_ = out.speed_limit;
    if (out.command == Command::kAvoid && !avoiding_ && obs.avoidance_found)
      startAvoidance(s_mission);

    TrackerOutput tr;
    if (pose_fresh) {
      tr = tracker_->update(pose_, speed_, out.state.max_speed);
      lateral_error_ = tr.lateral_error;
      if (avoiding_ && tracker_->progress() > avoid_length_ + 1.0) avoiding_ = false;  // rejoined
      if (tr.finished && !avoiding_ && !finished_) {
        finished_ = true;
        finished_at_ = t;
        NODELET_INFO("mission finished at t = %.2f s", t);
      }
    }
    DriveCommandData dc = driveCommand(out, tr, mission_.tractor);
    if (!pose_fresh) dc.speed = 0.0;  // no fresh pose: stand still
    if (stop_fence_ && pose_fresh && fence_reason_.empty()) {
      const double v = std::abs(dc.speed) > std::abs(speed_) ? dc.speed : speed_;
      const double beyond =
          stopBeyondFence(*stop_fence_, {pose_.x, pose_.y}, pose_.yaw, v, lateral_error_,
                          fence_off_path_, reaction_, deceleration_);
      if (beyond > 0.0) {
        std::ostringstream o;
        o << std::fixed << std::setprecision(2) << "halted before the geofence: " << lateral_error_
          << " m off the path at (" << pose_.x << ", " << pose_.y << "), braking at " << v
          << " m/s would end " << beyond << " m beyond it; an operator must take over";
        fence_reason_ = o.str();
        NODELET_ERROR_STREAM("mission supervisor: " << fence_reason_);
      }
    }
    if (!fence_reason_.empty()) dc.speed = 0.0;  // latched: an operator takes over
    const double speed = dc.speed;
    publishCommand(now, dc.speed, dc.steering_angle, dc.reduced_engine_rpm);
    last_command_ = commandName(out.command);
    if (finished_ && unplannable_.empty() && shutdown_when_finished_ && t - finished_at_ > 2.0)
      ros::requestShutdown();

    ToolGateInput g;
    g.now = t;
    g.rules_allow = out.tools_allowed;
    g.rules_stamp = t;
    const Task* task = mission_.tasks.empty() ? nullptr : &mission_.tasks[in.task_index];
    g.mission_wants = task && progress_->at(s_mission).tool_wanted &&
                      out.command != Command::kStop && speed > 0.05;
    g.pose = pose_;
    g.speed = speed_;
    g.position_sigma = position_sigma_;
    g.pose_stamp = pose_stamp_;
    g.localisation_lost = in.localisation_mode == "lost";
    g.localisation_stamp = localisation_stamp_;
    g.semantic_state = in.detected_state;
    g.semantic_consistent = out.action.semantic_consistent && (semantic_fresh || !use_semantic_);
    g.semantic_stamp = semantic_fresh ? semantic_stamp_ : t;
    g.canopy_known = use_semantic_ && use_canopy_;
    g.canopy_start = canopy_start_;
    g.canopy_end = canopy_end_;
    g.canopy_stamp = canopy_stamp_;
    const ToolGateDecision d = gate_->evaluate(g);
    publishTool(now, d.on, d.reason);
    gate_reason_ = d.reason;

    orchard_msgs::MissionState st;
    st.header.stamp = now;
    st.task = out.state.task;
    st.task_index = out.state.task_index;
    st.semantic_state = out.state.semantic_state;
    st.mode = out.state.mode;
    if (finished_ && !unplannable_.empty()) {  // halted where the plannable part ends
      st.mode = "stopped";
      st.task = unplannable_;
    }
    if (!fence_reason_.empty()) {
      st.mode = "stopped";
      st.task = fence_reason_;
    }
    st.allowed_services = out.state.allowed_services;
    st.max_speed = out.state.max_speed;
    st.obstacle_behaviour = out.state.obstacle_behaviour;
    st.path_status =
        avoiding_ ? std::string(orchard_msgs::MissionState::PATH_AVOIDANCE) : out.state.path_status;
    // Progress for the operator.
    if (mission_start_ < 0.0) mission_start_ = t;
    // next_task's go-to (the start of a resumed mission) is no task of the operator's
    const std::size_t skip = resumed_mission_ ? 1 : 0;
    st.tasks_total = static_cast<std::uint32_t>(tasks_before_ + mission_.tasks.size() - skip);
    st.tasks_done = finished_
                        ? st.tasks_total
                        : static_cast<std::uint32_t>(
                              tasks_before_ + (in.task_index > skip ? in.task_index - skip : 0));
    st.distance_total = static_cast<float>(distance_before_ + mission_path_.length());
    st.distance_done =
        static_cast<float>(distance_before_ + std::min(s_mission, mission_path_.length()));
    st.elapsed = static_cast<float>(t - mission_start_);
    st.expected_remaining =
        finished_ ? 0.0f
                  : static_cast<float>(rate_estimate_.eta(mission_path_.length() - s_mission));
    st.blocking_reason = !fence_reason_.empty()               ? fence_reason_
                         : finished_ && !unplannable_.empty() ? unplannable_
                                                              : out.blocking;
    st.stalled = out.stall.stalled;
    st.stalled_for = static_cast<float>(out.stall.stalled ? out.stall.duration : 0.0);
    st.stalls = static_cast<std::uint32_t>(out.stall.count);
    blocking_ = st.blocking_reason;
    slowed_ = out.slowed;
    state_pub_.publish(st);
    mode_ = st.mode;
    if (marker_pub_.getNumSubscribers() > 0 && t - last_marker_ >= 0.5) {
      last_marker_ = t;
      publishProgressMarker(now, st);
    }
    if (t - last_driven_publish_ > 1.0) {
      last_driven_publish_ = t;
      driven_.header.frame_id = frame_;
      driven_.header.stamp = now;
      driven_pub_.publish(driven_);
    }
  }

  // The planning worker thread: avoidance plans (up to the planner's 50 ms, a stall's thorough
  // plan up to seconds) and next_task's rest of the mission, off the control loop so that it
  // (and its heartbeat) keeps its rate; the latest result is used while fresh.
  void planWorker() {
    std::unique_lock<std::mutex> lock(plan_mutex_);
    while (true) {
      plan_cv_.wait(lock, [this] { return worker_stop_ || plan_job_ || defer_job_; });
      if (worker_stop_) return;
      std::optional<PlanJob> job;
      std::optional<DeferJob> defer;
      job.swap(plan_job_);
      defer.swap(defer_job_);
      lock.unlock();
      std::optional<DeferResult> deferred;
      std::optional<AvoidanceResult> avoided;
      try {
        if (defer) {  // not real time: seconds at most
          DeferResult r;
          worker_planner_->setObstacles(defer->cells.get());
          r.path = worker_planner_->missionPath(defer->mission, &r.starts, &r.stop);
          r.mission = std::move(defer->mission);
          r.why = defer->why;
          deferred = std::move(r);
        }
        if (job) {
          worker_planner_->setObstacles(job->cells.get());
          avoided = worker_planner_->avoid(job->path, job->s_now, job->pose, job->thorough);
          // a manoeuvre only where the rules allow one: not a route that rejoins the path
          // inside a lane's rows (the table halts there)
          if (avoided->status == AvoidanceResult::Status::kAvoidance) {
            const Rules& rules = supervisor_->rules();
            const TaskState ts = job->task_state;
            const auto where = manoeuvreWhereForbidden(
                avoided->path, job->path, job->s_now, avoided->goal_s, [&](const Point2& p) {
                  return rules.cell(map_->labelAt(p), ts).obstacle == ObstacleBehaviour::kAvoid;
                });
            if (where) {
              avoided->status = AvoidanceResult::Status::kNone;
              avoided->path = Path{};
            }
          }
        }
      } catch (const std::exception& e) {
        NODELET_ERROR_STREAM("mission supervisor: planning failed: " << e.what());
        if (defer && !deferred) deferred = DeferResult{Mission{}, Path{}, {}, e.what(), ""};
      }
      worker_planner_->setObstacles(nullptr);
      lock.lock();
      if (deferred) defer_result_ = std::move(deferred);
      if (avoided) {
        plan_result_ = std::move(avoided);
        plan_result_t_ = ros::Time::now().toSec();  // fresh from its completion
        ++plans_;
      }
    }
  }

  void stopWorker() {
    {
      std::lock_guard<std::mutex> lock(plan_mutex_);
      worker_stop_ = true;
    }
    plan_cv_.notify_all();
    if (worker_.joinable()) worker_.join();
  }

  // Passing: the forward laser and camera do not see beside and behind the tractor, and the
  // grid forgets unseen hits after its ttl; a standing obstacle beside the footprint would
  // vanish while the tractor is still passing it. Cells last seen in that blind zone (behind
  // the sensor, not yet behind the footprint) are remembered for the speed cap until the
  // footprint has passed them (or for 30 s); ahead of the sensor the live cells decide.
  void rememberBeside(double t) {
    const double c = std::cos(pose_.yaw), s = std::sin(pose_.yaw);
    const Footprint fp = planner_->footprint();
    auto local_x = [&](const Point2& q) { return c * (q.x() - pose_.x) + s * (q.y() - pose_.y); };
    for (const Point2& q : obstacles_->centres()) {
      const double lx = local_x(q);
      const double ly = -s * (q.x() - pose_.x) + c * (q.y() - pose_.y);
      if (lx < scan_.mount_x + 1.0 && lx > -fp.rear && std::abs(ly) < fp.half_width + 1.5)
        beside_[std::make_pair(std::lround(q.x() * 10.0), std::lround(q.y() * 10.0))] = {q, t};
    }
    for (auto it = beside_.begin(); it != beside_.end();) {
      const double lx = local_x(it->second.first);
      const bool live = lx >= scan_.mount_x + 1.0;  // ahead of the sensor: seen, or gone
      if (live || lx < -fp.rear - 0.5 || t - it->second.second > 30.0 || t < it->second.second)
        it = beside_.erase(it);
      else
        ++it;
    }
  }

  // next_task: the lane ahead deferred to the end of the mission, once per stall.
  void requestDeferral(double t, double s_mission) {
    defer_stall_ = stall_.count;
    std::string why = "no fresh pose";
    std::optional<Mission> m;
    if (have_pose_ && t - pose_stamp_ <= input_timeout_)
      m = deferLane(mission_, *map_, progress_->at(s_mission), pose_, &why);
    if (!m) {
      NODELET_WARN_STREAM("mission supervisor: next_task not possible: " << why);
      supervisor_->skipAlternative(t);
      return;
    }
    NODELET_INFO_STREAM("mission supervisor: planning the rest of the mission, " << why);
    std::lock_guard<std::mutex> lock(plan_mutex_);
    // the route starts where the tractor stands: cells in its footprint do not block it
    defer_job_ = DeferJob{std::move(*m),
                          std::make_unique<ObstacleCells>(obstacles_->without(
                              pose_, planner_->footprint(), obstacles_->margin())),
                          why};
    plan_cv_.notify_one();
  }

  void applyDeferral(DeferResult r, double t, double s_mission) {
    if (!stall_.stalled) {  // progress resumed while it was planned: keep the mission
      NODELET_INFO("mission supervisor: the stall ended before next_task was planned");
      return;
    }
    // the go-to's start and at least the route to the first lane
    if (r.starts.size() < 2 || r.path.length() <= 0.0) {
      NODELET_WARN_STREAM(
          "mission supervisor: next_task not possible: " << (r.stop.empty() ? "no route" : r.stop));
      supervisor_->skipAlternative(t);
      return;
    }
    const std::size_t done = progress_->at(s_mission).task_index;
    tasks_before_ += done > 0 && resumed_mission_ ? done - 1 : done;
    distance_before_ += s_mission;
    mission_ = std::move(r.mission);
    unplannable_ = r.stop;
    if (!unplannable_.empty()) mission_.tasks.resize(r.starts.size());
    mission_path_ = std::move(r.path);
    task_start_s_ = std::move(r.starts);
    progress_ =
        std::make_unique<MissionProgress>(mission_, *map_, task_start_s_, mission_path_.length());
    tracker_->setPath(mission_path_);
    avoiding_ = false;
    spliced_ = false;
    beside_.clear();
    avoidance_.reset();
    resumed_mission_ = true;
    ++deferrals_;
    supervisor_->restart(t, 0.0);
    path_pub_.publish(toPathMsg(mission_path_, frame_, ros::Time::now(), 0.5));
    NODELET_WARN_STREAM("mission supervisor: " << r.why << ": " << mission_.tasks.size()
                                               << " tasks, " << mission_path_.length() << " m"
                                               << (unplannable_.empty() ? "" : "; ")
                                               << unplannable_);
  }

  void startAvoidance(double s_mission) {
    // The tracker follows the avoidance route to the short-term destination, then the rest
    // of the mission path from there.
    // The planner's goal_s is on the path it was given: the tracker's.
    Path spliced = avoidance_->path;
    Path rest;
    const double from = avoidance_->goal_s;
    for (const PathPoint& p : tracker_->path().points) {
      if (p.s < from) continue;
      PathPoint q = p;
      q.s -= from;
      rest.points.push_back(q);
    }
    spliced.append(rest);
    const double goal_mission = toMission(from);
    avoid_length_ = avoidance_->path.length();
    avoid_from_s_ = s_mission;
    avoid_goal_s_ = goal_mission;
    spliced_ = true;
    tracker_->setPath(spliced);
    avoiding_ = true;
    ++avoidances_;
    avoid_pub_.publish(toPathMsg(avoidance_->path, frame_, ros::Time::now(), 0.2));
    NODELET_INFO_STREAM("mission: avoidance route of " << avoid_length_ << " m to s = " << from);
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (!error_.empty()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, error_);
      return;
    }
    if (!fence_reason_.empty()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, fence_reason_);
    } else if (finished_ && !unplannable_.empty()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "halted: " + unplannable_);
    } else if (finished_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "mission finished");
    } else if (mode_ == "initialising") {
      stat.summary(self_start_kind_ == "gave_up" ? diagnostic_msgs::DiagnosticStatus::ERROR
                                                 : diagnostic_msgs::DiagnosticStatus::WARN,
                   self_start_status_);
    } else if (stall_.stalled) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, stall_.reason);
    } else if (!blocking_.empty()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "mode " + mode_ + ": " + blocking_);
    } else {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "mode " + mode_);
    }
    stat.add("mission", mission_.source);
    stat.add("tasks", mission_.tasks.size());
    stat.add("path length (m)", mission_path_.length());
    stat.add("progress (m)", missionS());
    stat.add("command", last_command_);
    stat.add("lateral error (m)", lateral_error_);
    stat.add("sprayer gate", gate_reason_);
    stat.add("avoidance routes", avoidances_);
    stat.add("avoidance plans", plans_);
    stat.add("unmapped obstacle cells", obstacles_ ? obstacles_->size() : 0);
    stat.add("moving obstacles tracked", moving_ ? moving_->movingCount() : 0);
    stat.add("yields to moving obstacles", yields_);
    stat.add("stalls", stall_.count);
    stat.add("lanes deferred (next_task)", deferrals_);
    stat.add("speed limited by", slowed_.empty() ? std::string("-") : slowed_);
  }

  std::string frame_;
  // stalls and progress (StallMonitor in the supervisor; ProgressRate for the expected end)
  bool replan_requested_ = false, resume_requested_ = false;
  double last_thorough_ = -1e9;
  StallStatus stall_;
  int stalls_reported_ = 0;
  ProgressRate rate_estimate_;
  double mission_start_ = -1.0, last_marker_ = -1.0;
  std::string blocking_;
  ros::Publisher marker_pub_;
  double rate_ = 20.0, input_timeout_ = 0.5, obstacle_max_age_ = 1.0, replan_interval_ = 1.0,
         lookahead_ = 12.0, finished_at_ = -1.0;
  bool shutdown_when_finished_ = false;
  double tool_valid_for_ = 0.2;
  std::optional<SelfStartParams> self_start_;
  ScanView scan_;
  double scan_stamp_ = -1e9, creep_driven_ = 0.0;
  std::optional<Point2> odom_last_;
  bool creeping_ = false;
  std::string self_start_status_, self_start_kind_;
  std::optional<orchard_map::Geofence> stop_fence_;
  double deceleration_ = 0.8, reaction_ = 0.6, fence_off_path_ = 0.5;
  std::string fence_reason_;  ///< why the fence guard halted the mission (empty: it did not)
  std::string unplannable_;   ///< why the mission ends before its last task (empty: it does not)
  bool watchdog_stop_ = false;
  double watchdog_stamp_ = -1e9;
  bool use_semantic_ = true;
  std::shared_ptr<const orchard_map::OrchardMap> map_;
  Mission mission_;
  std::unique_ptr<MissionSupervisor> supervisor_;
  std::unique_ptr<Planner> planner_;
  std::unique_ptr<ObstacleCells> obstacles_;
  ObstacleCellParams cell_params_;
  std::optional<PassingParams> passing_;  ///< rules `passing:` (nullopt: none)
  /// rememberBeside(): cells last seen beside the tractor, by 0.1 m key: (centre, stamp)
  std::map<std::pair<long, long>, std::pair<Point2, double>> beside_;
  static constexpr double kPassingStep = 0.2;  ///< m between checks (the planner's check_step)
  std::string slowed_;                         ///< SupervisorOutput::slowed of the last step
  std::unique_ptr<MovingObstacles> moving_;
  bool predict_moving_ = true, yielding_ = false, use_canopy_ = true;
  double canopy_start_ = std::nan(""), canopy_end_ = std::nan(""), canopy_stamp_ = -1e9;
  long yields_ = 0;
  double last_rule_speed_ = 0.0;
  std::unique_ptr<ToolGate> gate_;
  std::unique_ptr<PathTracker> tracker_;
  std::unique_ptr<MissionProgress> progress_;
  Path mission_path_;
  std::vector<double> task_start_s_;
  std::optional<AvoidanceResult> avoidance_;
  struct PlanJob {
    Path path;
    double s_now = 0.0;
    Pose2 pose;
    std::unique_ptr<ObstacleCells> cells;
    double t = 0.0;
    bool thorough = false;  ///< a stall's fresh plan: farther destinations, 2 s budget
    TaskState task_state = TaskState::kTransit;  ///< for the rules along the route
  };
  std::optional<DeferJob> defer_job_;
  std::optional<DeferResult> defer_result_;
  int defer_stall_ = 0;           ///< the stall whose next_task was tried (once per stall)
  std::size_t tasks_before_ = 0;  ///< tasks done before the current mission path (next_task)
  double distance_before_ = 0.0;  ///< m driven on earlier mission paths (next_task)
  bool resumed_mission_ = false;  ///< the current mission starts with next_task's go-to
  long deferrals_ = 0;
  std::mutex plan_mutex_;
  std::optional<PlanJob> plan_job_;
  std::optional<AvoidanceResult> plan_result_;
  double plan_result_t_ = -1e9;
  long plans_ = 0;
  std::unique_ptr<Planner> worker_planner_;
  std::condition_variable plan_cv_;
  bool worker_stop_ = false;
  std::thread worker_;  ///< planWorker(), started last in onInit, joined in the destructor
  bool avoiding_ = false, finished_ = false, have_pose_ = false;
  bool spliced_ = false;  ///< the tracker's path is an avoidance route + the rest (toMission)
  double avoid_length_ = 0.0, avoid_from_s_ = 0.0, avoid_goal_s_ = 0.0, last_plan_ = -1e9;
  long avoidances_ = 0;
  Pose2 pose_;
  double speed_ = 0.0, position_sigma_ = 0.0, pose_stamp_ = -1e9, localisation_stamp_ = -1e9,
         semantic_stamp_ = -1e9, obstacle_stamp_ = -1e9, last_steering_ = 0.0, lateral_error_ = 0.0,
         last_driven_publish_ = -1e9;
  std::string localisation_mode_ = "lost", mode_, last_command_ = "stop", gate_reason_, error_;
  Label detected_ = Label::kOpenField;
  bool semantic_consistent_ = false;
  nav_msgs::Path driven_;
  ros::Publisher cmd_pub_, twist_pub_, sprayer_pub_, tool_pub_, state_pub_, heartbeat_pub_,
      path_pub_, avoid_pub_, driven_pub_;
  std::vector<ros::Subscriber> subs_;
  ros::Timer timer_;
  ros::WallTimer diag_timer_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
};

}  // namespace orchard_mission

PLUGINLIB_EXPORT_CLASS(orchard_mission::MissionNodelet, nodelet::Nodelet)
