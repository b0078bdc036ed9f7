// One simulated run: world, tractor, sensor models and the route (open loop) or the
// stack's drive commands (closed loop), stepped on a fixed clock of 1/300 s so that every
// sensor rate (300 / k Hz: laser 37.5, stereo 10, GPS 10, encoders 50, gyro 100) has exact
// stamps. ROS-free; the ROS layer translates SimOutputs into messages.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "orchard_map/orchard_map.hpp"
#include "orchard_sim/route.hpp"
#include "orchard_sim/scenario.hpp"
#include "orchard_sim/sensors.hpp"
#include "orchard_sim/tractor.hpp"
#include "orchard_sim/world.hpp"

namespace orchard_sim {

struct SimulationParams {
  TractorParams tractor;
  LaserParams laser;
  StereoParams stereo;
  GpsParams gps;
  OdometryParams odometry;
  RouteParams route;
  WorldParams world;
  double truth_rate = 50.0;      ///< Hz, ground truth, labels and active faults
  double command_timeout = 0.5;  ///< s, closed loop: no fresh drive command -> stop
};

/// What became due in one step (empty optionals: nothing of that kind now).
struct SimOutputs {
  double t = 0.0;
  std::optional<LaserScanData> laser;    ///< absent during a laser dropout fault
  std::optional<PointCloudData> stereo;  ///< absent during a stereo dropout fault
  std::optional<GpsFixData> gps;         ///< absent during a gps dropout fault
  std::optional<EncoderData> encoders;
  std::optional<SteeringData> steering;
  std::optional<GyroData> gyro;
  bool truth = false;  ///< ground truth, label and faults due
  orchard_map::Label label = orchard_map::Label::kOpenField;  ///< map label at the true pose
  std::vector<const FaultSpec*> faults;                       ///< active now (when truth is due)
  bool route_spray = false;  ///< open loop: the route's sprayer state
  int route_task = 0;
};

class Simulation {
 public:
  static constexpr int kStepsPerSecond = 300;

  /// open_loop: the tractor follows the default serpentine route by itself: the route of
  /// `route_map` when given (the stack's a-priori map where it differs from the world `map`,
  /// to stage map errors), else of the world.
  Simulation(const Scenario& scenario, std::shared_ptr<const orchard_map::OrchardMap> map,
             const SimulationParams& params, bool open_loop,
             std::shared_ptr<const orchard_map::OrchardMap> route_map = nullptr);
  ~Simulation();

  /// Closed loop: the latest drive command, with the sim time it arrived.
  void setCommand(double speed, double steering, double t_received);

  /// Advances one step (1/300 s) and returns what is due.
  const SimOutputs& step();

  double time() const;
  /// Scenario duration reached, or (open loop) the route is finished.
  bool finished() const;
  const TractorState& truth() const;
  const Route& route() const;
  const World& world() const;
  const Scenario& scenario() const;
  const SimulationParams& params() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace orchard_sim
