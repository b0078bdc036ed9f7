// The simulated orchard: trunks, porous canopies, fences/hedges/walls, gently sloped grassy
// ground and actors (people, boxes), built from the map and the scenario. Answers ray casts
// for the laser and the stereo camera, and sky visibility for the GPS model. ROS-free.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include "orchard_map/orchard_map.hpp"
#include "orchard_sim/scenario.hpp"

namespace orchard_sim {

using Rng = std::mt19937_64;

/// What a ray hit.
enum class HitKind { kNone, kGround, kTrunk, kCanopy, kStructure, kPerson, kBox };

struct Hit {
  double range = std::numeric_limits<double>::infinity();  ///< along the ray, m
  HitKind kind = HitKind::kNone;
};

struct WorldParams {
  double ground_slope_x = 0.0;  ///< dz/dx of the ground plane (gentle slope), rad ~ value
  double ground_slope_y = 0.0;
  // Probability per metre travelled inside a canopy that a ray is stopped by foliage
  // (summer: dense leaves; winter: bare branches).
  double canopy_extinction_summer = 2.5;   ///< 1/m
  double canopy_extinction_winter = 0.25;  ///< 1/m
  double hedge_extinction = 6.0;           ///< 1/m, hedges are porous too
  double fence_hit_probability = 0.6;      ///< a wire/mesh fence stops a ray with this probability
  double person_radius = 0.25;
  double person_height = 1.75;
};

class World {
 public:
  World(const orchard_map::OrchardMap& map, const Scenario& scenario, WorldParams params = {});
  ~World();
  World(World&&) noexcept;

  const orchard_map::OrchardMap& map() const;
  const WorldParams& params() const;

  /// Moves the actors to their positions at scenario time t (s).
  void setTime(double t);
  /// Actor footprints now: centre, radius (people) or box half sizes.
  struct ActorState {
    ActorSpec::Type type;
    Eigen::Vector3d centre;     ///< ground contact point x, y, z
    Eigen::Vector3d half_size;  ///< box: half extents; person: radius, radius, height/2
    bool present;
  };
  const std::vector<ActorState>& actors() const;

  /// Ground height at p (m), the sloped plane.
  double groundHeight(const Point2& p) const;

  /// Casts a ray from `origin` along unit `dir` (map frame, z up) up to `max_range`;
  /// porous volumes (canopies, hedges, fences) stop it at random, drawn from `rng`.
  /// Uses a spatial grid over the trees: cost grows with the cells crossed, not the tree count.
  Hit castRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double max_range,
              Rng& rng) const;

  /// Fraction (0..1) of the sky above 15 deg elevation not blocked by canopies or hedges,
  /// seen from an antenna at p, height h (for the GPS visibility model).
  double skyVisibility(const Point2& p, double antenna_height) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace orchard_sim
