#include "orchard_sim/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace orchard_sim {

namespace {
// Steps between two outputs of a sensor at `rate` Hz; the rate must divide 300 Hz.
int period(double rate, const char* what) {
  const double steps = Simulation::kStepsPerSecond / rate;
  const long k = std::lround(steps);
  if (rate <= 0.0 || k < 1 || std::abs(steps - k) > 1e-9) {
    throw std::invalid_argument(std::string(what) + " rate " + std::to_string(rate) +
                                " Hz must divide 300 Hz");
  }
  return static_cast<int>(k);
}
}  // namespace

struct Simulation::Impl {
  Scenario scenario;
  std::shared_ptr<const orchard_map::OrchardMap> map;
  SimulationParams params;
  bool open_loop;
  World world;
  Route route;
  std::unique_ptr<RouteFollower> follower;
  std::unique_ptr<Tractor> tractor;
  GpsModel gps;
  OdometrySensors odometry;
  Rng laser_rng, stereo_rng, tractor_rng;
  std::int64_t step_index = 0;
  int laser_period, stereo_period, gps_period, encoder_period, steering_period, gyro_period,
      truth_period;
  double cmd_speed = 0.0, cmd_steering = 0.0, cmd_time = -1e9;
  bool route_finished = false;
  SimOutputs out;

  Impl(const Scenario& s, std::shared_ptr<const orchard_map::OrchardMap> m,
       const SimulationParams& p, bool ol, const orchard_map::OrchardMap* route_map)
      : scenario(s),
        map(std::move(m)),
        params(p),
        open_loop(ol),
        world(*map, scenario, p.world),
        // The approach is driven open loop only: closed loop starts where the stack is told the
        // tractor stands (check_scenario: the default route's start, or `start:`).
        route(prependApproach(makeSerpentineRoute(route_map ? *route_map : *map, p.route),
                              ol ? s.approach : std::vector<Eigen::Vector2d>{}, p.route)),
        gps(p.gps, s.seed * 7919 + 1),
        odometry(p.odometry, s.seed * 7919 + 2),
        laser_rng(s.seed * 7919 + 3),
        stereo_rng(s.seed * 7919 + 4),
        tractor_rng(s.seed * 7919 + 5),
        laser_period(period(p.laser.rate, "laser")),
        stereo_period(period(p.stereo.rate, "stereo")),
        gps_period(period(p.gps.rate, "gps")),
        encoder_period(period(p.odometry.encoder_rate, "encoder")),
        steering_period(period(p.odometry.steering_rate, "steering")),
        gyro_period(period(p.odometry.gyro_rate, "gyro")),
        truth_period(period(p.truth_rate, "truth")) {
    if (route.points.size() < 2) throw std::invalid_argument("the map yields no route");
    TractorParams tp = p.tractor;
    tp.trailer = tp.trailer || s.trailer;
    const Point2 a = route.points[0].p, b = route.points[1].p;
    if (s.start) {
      tractor = std::make_unique<Tractor>(tp, s.start->x(), s.start->y(), s.start->z());
    } else {
      tractor =
          std::make_unique<Tractor>(tp, a.x(), a.y(), std::atan2(b.y() - a.y(), b.x() - a.x()));
    }
    follower = std::make_unique<RouteFollower>(route, tp.wheelbase);
  }

  const SimOutputs& step() {
    const double dt = 1.0 / kStepsPerSecond;
    // Drive: route follower (open loop) or the latest command with a fail-safe timeout.
    const TractorState& st = tractor->state();
    double speed = 0.0, steering = st.steering_angle;
    bool spray = false;
    int task = 0;
    if (open_loop) {
      const auto c = follower->update(st.x, st.y, st.yaw);
      speed = c.finished ? 0.0 : c.speed;
      steering = c.steering;
      spray = c.spray;
      task = c.task;
      route_finished = c.finished && std::abs(st.speed) < 0.05;
    } else if (st.t - cmd_time <= params.command_timeout) {
      speed = cmd_speed;
      steering = cmd_steering;
    }
    tractor->step(dt, speed, steering, tractor_rng);
    ++step_index;

    const TractorState& truth = tractor->state();
    out = SimOutputs{};
    out.t = truth.t;
    out.route_spray = spray;
    out.route_task = task;
    world.setTime(truth.t);
    auto due = [&](int k) { return step_index % k == 0; };
    if (due(laser_period)) {
      auto scan = simulateLaser(world, truth, params.laser, scenario, laser_rng);
      const FaultSpec* f = activeFault(scenario, "laser", truth.t);
      if (!(f && f->type == "dropout")) out.laser = std::move(scan);
    }
    if (due(stereo_period)) {
      auto cloud = simulateStereo(world, truth, params.stereo, scenario, stereo_rng);
      const FaultSpec* f = activeFault(scenario, "stereo", truth.t);
      if (!(f && f->type == "dropout")) out.stereo = std::move(cloud);
    }
    if (due(gps_period)) {
      const double c = std::cos(truth.yaw), s = std::sin(truth.yaw);
      const auto& m = params.gps.mount.xyz;
      const Point2 antenna(truth.x + c * m.x() - s * m.y(), truth.y + s * m.x() + c * m.y());
      const double vis = world.skyVisibility(antenna, m.z());
      auto fix = gps.sample(truth, vis, scenario);
      if (fix.valid) out.gps = fix;
    }
    if (due(encoder_period)) {
      EncoderData e{};
      if (odometry.encoders(truth, scenario, e)) out.encoders = e;
    }
    if (due(steering_period)) {
      SteeringData sd{};
      if (odometry.steering(truth, scenario, sd)) out.steering = sd;
    }
    if (due(gyro_period)) {
      GyroData g{};
      if (odometry.gyro(truth, scenario, g)) out.gyro = g;
    }
    if (due(truth_period)) {
      out.truth = true;
      out.label = map->labelAt({truth.x, truth.y});
      out.faults = activeFaults(scenario, truth.t);
    }
    return out;
  }
};

Simulation::Simulation(const Scenario& scenario, std::shared_ptr<const orchard_map::OrchardMap> map,
                       const SimulationParams& params, bool open_loop,
                       std::shared_ptr<const orchard_map::OrchardMap> route_map)
    : impl_(std::make_unique<Impl>(scenario, std::move(map), params, open_loop, route_map.get())) {}
Simulation::~Simulation() = default;

void Simulation::setCommand(double speed, double steering, double t_received) {
  impl_->cmd_speed = speed;
  impl_->cmd_steering = steering;
  impl_->cmd_time = t_received;
}

const SimOutputs& Simulation::step() { return impl_->step(); }
double Simulation::time() const { return impl_->tractor->state().t; }
bool Simulation::finished() const {
  return impl_->route_finished || time() >= impl_->scenario.duration;
}
const TractorState& Simulation::truth() const { return impl_->tractor->state(); }
const Route& Simulation::route() const { return impl_->route; }
const World& Simulation::world() const { return impl_->world; }
const Scenario& Simulation::scenario() const { return impl_->scenario; }
const SimulationParams& Simulation::params() const { return impl_->params; }

}  // namespace orchard_sim
