#include "orchard_semantic/obstacle_grid.hpp"

#include <octomap/OcTreeNode.h>
#include <octomap/OccupancyOcTreeBase.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace orchard_semantic {

namespace {

// OctoMap's node with access to its child array, for the window clean-up below.
// (octomap::OcTreeBaseImpl::deleteNode leaves an emptied parent's child array allocated and
// then deletes the parent with its destructor's assertion children == NULL failing, so the
// library's deleteNode cannot prune whole regions; this tree frees subtrees itself.)
class WindowNode : public octomap::OcTreeNode {
 public:
  static void detachChild(WindowNode* parent, unsigned i) { parent->children[i] = nullptr; }
  static void freeChildArray(WindowNode* n) {
    delete[] n->children;
    n->children = nullptr;
  }
};

}  // namespace

/// octomap::OcTree with the window clean-up (same node data and tree type name).
class WindowOcTree : public octomap::OccupancyOcTreeBase<WindowNode> {
 public:
  explicit WindowOcTree(double res) : octomap::OccupancyOcTreeBase<WindowNode>(res) {}
  WindowOcTree* create() const override { return new WindowOcTree(resolution); }
  std::string getTreeType() const override { return "OcTree"; }

  /// Deletes the subtrees entirely outside the disc (cx, cy, r) and the leaves whose centre is
  /// outside it; returns the number of leaves removed.
  std::size_t clearOutsideDisc(double cx, double cy, double r) {
    if (root == nullptr) return 0;
    const std::size_t before = getNumLeafNodes();
    const octomap::OcTreeKey root_key(tree_max_val, tree_max_val, tree_max_val);
    if (prune(root, root_key, 0, cx, cy, r)) {
      deleteNodeRecurs(root);
      root = nullptr;
    }
    tree_size = calcNumNodes();
    size_changed = true;
    return before - getNumLeafNodes();
  }

 private:
  // True when `n` is to be deleted by the caller (outside, or emptied).
  bool prune(WindowNode* n, const octomap::OcTreeKey& key, unsigned depth, double cx, double cy,
             double r) {
    const double half = 0.5 * getNodeSize(depth);
    const double x = keyToCoord(key[0], depth), y = keyToCoord(key[1], depth);
    const double ax = std::abs(cx - x), ay = std::abs(cy - y);
    const double nx = std::max(ax - half, 0.0), ny = std::max(ay - half, 0.0);
    if (nx * nx + ny * ny > r * r) return true;  // entirely outside
    if (!nodeHasChildren(n)) return ax * ax + ay * ay > r * r;
    const double fx = ax + half, fy = ay + half;
    if (fx * fx + fy * fy <= r * r) return false;  // entirely inside
    const octomap::key_type offset = tree_max_val >> (depth + 1);
    for (unsigned i = 0; i < 8; ++i) {
      if (!nodeChildExists(n, i)) continue;
      octomap::OcTreeKey child_key;
      octomap::computeChildKey(i, offset, key, child_key);
      WindowNode* child = getNodeChild(n, i);
      if (prune(child, child_key, depth + 1, cx, cy, r)) {
        deleteNodeRecurs(child);
        WindowNode::detachChild(n, i);
      }
    }
    if (!nodeHasChildren(n)) {
      WindowNode::freeChildArray(n);
      return true;
    }
    n->updateOccupancyChildren();
    return false;
  }
};

namespace {

void require(bool ok, const char* field, double value, const char* what) {
  if (ok) return;
  std::ostringstream os;
  os << "ObstacleGridParams." << field << " = " << value << ": " << what;
  throw std::invalid_argument(os.str());
}

bool finitePositive(double v) { return std::isfinite(v) && v > 0.0; }

// Calls fn(centre) for every occupied finest-resolution cell whose centre lies in the box
// [lo, hi]; pruned occupied leaves are expanded into their finest cells.
template <typename Fn>
void forEachOccupied(const WindowOcTree& tree, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                     Fn&& fn) {
  const double res = tree.getResolution();
  const unsigned depth = tree.getTreeDepth();
  const octomap::point3d bmin(static_cast<float>(lo.x()), static_cast<float>(lo.y()),
                              static_cast<float>(lo.z()));
  const octomap::point3d bmax(static_cast<float>(hi.x()), static_cast<float>(hi.y()),
                              static_cast<float>(hi.z()));
  auto inside = [&](const Eigen::Vector3d& c) {
    return (c.array() >= lo.array()).all() && (c.array() <= hi.array()).all();
  };
  for (auto it = tree.begin_leafs_bbx(bmin, bmax), end = tree.end_leafs_bbx(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const octomap::point3d c = it.getCoordinate();
    const Eigen::Vector3d centre(c.x(), c.y(), c.z());
    if (it.getDepth() >= depth) {
      if (inside(centre)) fn(centre);
      continue;
    }
    const int n = 1 << (depth - it.getDepth());
    const double size = it.getSize();
    const Eigen::Vector3d base = centre - Eigen::Vector3d::Constant(0.5 * size - 0.5 * res);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        for (int k = 0; k < n; ++k) {
          const Eigen::Vector3d q = base + res * Eigen::Vector3d(i, j, k);
          if (inside(q)) fn(q);
        }
      }
    }
  }
}

}  // namespace

void ObstacleGridParams::validate() const {
  require(finitePositive(resolution) && resolution >= 0.01, "resolution", resolution,
          "must be finite and >= 0.01 m");
  require(finitePositive(max_range), "max_range", max_range, "must be finite and > 0");
  require(std::isfinite(ground_band) && ground_band >= 0.0, "ground_band", ground_band,
          "must be finite and >= 0");
  require(finitePositive(max_height) && max_height > ground_band, "max_height", max_height,
          "must be finite and > ground_band");
  require(finitePositive(window_radius) && window_radius >= max_range, "window_radius",
          window_radius, "must be finite and >= max_range (else fresh cells are deleted)");
  require(finitePositive(window_update_distance) && window_update_distance < window_radius,
          "window_update_distance", window_update_distance,
          "must be finite, > 0 and < window_radius");
  require(prob_hit > 0.5 && prob_hit < 1.0, "prob_hit", prob_hit, "must be in (0.5, 1)");
  require(prob_miss > 0.0 && prob_miss < 0.5, "prob_miss", prob_miss, "must be in (0, 0.5)");
  require(occupancy_threshold > 0.0 && occupancy_threshold < 1.0, "occupancy_threshold",
          occupancy_threshold, "must be in (0, 1)");
}

ObstacleGrid::ObstacleGrid(const ObstacleGridParams& params) : params_(params) {
  params_.validate();
  tree_ = std::make_unique<WindowOcTree>(params_.resolution);
  tree_->setProbHit(params_.prob_hit);
  tree_->setProbMiss(params_.prob_miss);
  tree_->setOccupancyThres(params_.occupancy_threshold);
}

ObstacleGrid::~ObstacleGrid() = default;
ObstacleGrid::ObstacleGrid(ObstacleGrid&&) noexcept = default;
ObstacleGrid& ObstacleGrid::operator=(ObstacleGrid&&) noexcept = default;

void ObstacleGrid::insert(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& origin,
                          const Eigen::Vector4d& ground) {
  if (!origin.allFinite()) {
    std::ostringstream os;
    os << "ObstacleGrid::insert: sensor origin (" << origin.transpose() << ") is not finite";
    throw std::invalid_argument(os.str());
  }
  octomap::OcTreeKey origin_key;
  if (!tree_->coordToKeyChecked(origin.x(), origin.y(), origin.z(), origin_key)) {
    std::ostringstream os;
    os << "ObstacleGrid::insert: sensor origin (" << origin.transpose()
       << ") is outside the octree's extent (+-" << 32768.0 * params_.resolution << " m)";
    throw std::invalid_argument(os.str());
  }
  const Eigen::Vector3d n = ground.head<3>();
  if (!ground.allFinite() || std::abs(n.norm() - 1.0) > 1e-3 || n.z() <= 0.0) {
    std::ostringstream os;
    os << "ObstacleGrid::insert: ground plane (" << ground.transpose()
       << ") must have a unit normal pointing up";
    throw std::invalid_argument(os.str());
  }
  const octomap::point3d o(static_cast<float>(origin.x()), static_cast<float>(origin.y()),
                           static_cast<float>(origin.z()));
  octomap::Pointcloud obstacles;
  octomap::KeySet ground_free;
  octomap::KeyRay ray;
  for (const auto& p : points) {
    if (!p.allFinite()) continue;
    const double h = n.dot(p) + ground.w();
    if (h > params_.max_height) continue;
    Eigen::Vector3d q = p;
    const double range = (p - origin).norm();
    const bool truncated = range > params_.max_range;
    if (truncated) q = origin + (p - origin) * (params_.max_range / range);
    const octomap::point3d e(static_cast<float>(q.x()), static_cast<float>(q.y()),
                             static_cast<float>(q.z()));
    if (h > params_.ground_band && !truncated) {
      obstacles.push_back(e);
    } else if (tree_->computeRayKeys(o, e, ray)) {
      // Ground point or beyond max range: free up to the end, the end cell left as it is.
      ground_free.insert(ray.begin(), ray.end());
    }
  }
  for (const auto& k : ground_free) tree_->updateNode(k, false);
  // Ray casting from the sensor origin; in one scan an occupied end cell wins over free.
  if (obstacles.size() > 0) tree_->insertPointCloud(obstacles, o, params_.max_range, false, true);
}

std::size_t ObstacleGrid::setTractorPosition(const Eigen::Vector2d& xy) {
  if (window_initialised_ && (xy - last_cleanup_).norm() < params_.window_update_distance) {
    return 0;
  }
  window_initialised_ = true;
  last_cleanup_ = xy;
  return clearOutside(xy);
}

std::size_t ObstacleGrid::clearOutside(const Eigen::Vector2d& xy) {
  return tree_->clearOutsideDisc(xy.x(), xy.y(), params_.window_radius);
}

CellState ObstacleGrid::cellState(const Eigen::Vector3d& p) const {
  const WindowNode* n = tree_->search(p.x(), p.y(), p.z());
  if (n == nullptr) return CellState::kUnknown;
  return tree_->isNodeOccupied(n) ? CellState::kOccupied : CellState::kFree;
}

const octomap::AbstractOccupancyOcTree& ObstacleGrid::tree() const { return *tree_; }

std::vector<Eigen::Vector3d> ObstacleGrid::occupiedCentres() const {
  std::vector<Eigen::Vector3d> out;
  if (tree_->size() == 0) return out;
  double x0, y0, z0, x1, y1, z1;
  tree_->getMetricMin(x0, y0, z0);
  tree_->getMetricMax(x1, y1, z1);
  const double pad = params_.resolution;
  forEachOccupied(*tree_, Eigen::Vector3d(x0, y0, z0).array() - pad,
                  Eigen::Vector3d(x1, y1, z1).array() + pad,
                  [&](const Eigen::Vector3d& c) { out.push_back(c); });
  return out;
}

bool ObstacleGrid::isOccupied(double x, double y, double z_min, double z_max) const {
  octomap::OcTreeKey key;
  if (!tree_->coordToKeyChecked(x, y, 0.0, key)) return false;
  const octomap::point3d c = tree_->keyToCoord(key);
  const double h = 0.49 * params_.resolution;  // the column of (x, y): its cell centres only
  bool found = false;
  forEachOccupied(*tree_, Eigen::Vector3d(c.x() - h, c.y() - h, z_min),
                  Eigen::Vector3d(c.x() + h, c.y() + h, z_max),
                  [&](const Eigen::Vector3d&) { found = true; });
  return found;
}

CollisionResult ObstacleGrid::queryFootprint(const Footprint& fp, double x, double y, double yaw,
                                             double radius) const {
  if (!(fp.front + fp.rear >= 0.0) || !(fp.half_width >= 0.0) || !(fp.z_max >= fp.z_min) ||
      !(radius >= 0.0) || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(yaw)) {
    std::ostringstream os;
    os << "ObstacleGrid::queryFootprint: invalid footprint (front " << fp.front << ", rear "
       << fp.rear << ", half_width " << fp.half_width << ", z " << fp.z_min << ".." << fp.z_max
       << "), radius " << radius << " or pose (" << x << ", " << y << ", " << yaw << ")";
    throw std::invalid_argument(os.str());
  }
  const double c = std::cos(yaw), s = std::sin(yaw);
  // Axis-aligned box around the rectangle grown by the search radius.
  Eigen::Vector2d lo(x, y), hi(x, y);
  for (const double u : {-fp.rear, fp.front}) {
    for (const double v : {-fp.half_width, fp.half_width}) {
      const Eigen::Vector2d q(x + c * u - s * v, y + s * u + c * v);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  const double grow = radius + params_.resolution;
  const double half = 0.5 * params_.resolution;
  CollisionResult out;
  forEachOccupied(*tree_, Eigen::Vector3d(lo.x() - grow, lo.y() - grow, fp.z_min),
                  Eigen::Vector3d(hi.x() + grow, hi.y() + grow, fp.z_max),
                  [&](const Eigen::Vector3d& cell) {
                    const double dx = cell.x() - x, dy = cell.y() - y;
                    const double u = c * dx + s * dy, v = -s * dx + c * dy;
                    const double du = std::max({-fp.rear - u, 0.0, u - fp.front});
                    const double dv = std::max(std::abs(v) - fp.half_width, 0.0);
                    const double d = std::hypot(du, dv);
                    if (du <= half && dv <= half) out.collision = true;
                    if (d <= radius && d < out.distance) {
                      out.distance = d;
                      out.nearest = cell;
                    }
                  });
  return out;
}

CollisionResult ObstacleGrid::querySegment(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                           double half_width, double z_min, double z_max,
                                           double radius) const {
  Footprint fp;
  fp.rear = 0.0;
  fp.front = (b - a).norm();
  fp.half_width = half_width;
  fp.z_min = z_min;
  fp.z_max = z_max;
  const double yaw = fp.front > 0.0 ? std::atan2(b.y() - a.y(), b.x() - a.x()) : 0.0;
  return queryFootprint(fp, a.x(), a.y(), yaw, radius);
}

std::size_t ObstacleGrid::leafCount() const { return tree_->getNumLeafNodes(); }

std::size_t ObstacleGrid::memoryBytes() const { return tree_->memoryUsage(); }

}  // namespace orchard_semantic
