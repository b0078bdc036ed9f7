// Thin nodelet: loads the orchard map through the core library and publishes it latched
// as rviz markers plus the datum; reports load state on /diagnostics. No maths here.
#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/NavSatFix.h>
#include <visualization_msgs/MarkerArray.h>

#include <memory>
#include <optional>
#include <pluginlib/class_list_macros.hpp>

#include "orchard_common/data_file.hpp"
#include "orchard_map/orchard_map.hpp"

namespace orchard_map {

namespace {

std_msgs::ColorRGBA rgba(float r, float g, float b, float a) {
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = a;
  return c;
}

std_msgs::ColorRGBA labelColour(Label l, float alpha) {
  switch (l) {
    case Label::kOpenField:
      return rgba(0.62f, 0.62f, 0.58f, alpha);
    case Label::kHeadland:
      return rgba(0.85f, 0.72f, 0.42f, alpha);
    case Label::kDenseTrees:
      return rgba(0.05f, 0.40f, 0.12f, alpha);
    case Label::kSparseTrees:
      return rgba(0.45f, 0.80f, 0.30f, alpha);
    case Label::kEndOfRow:
      return rgba(0.90f, 0.35f, 0.15f, alpha);
  }
  return rgba(1, 1, 1, alpha);
}

geometry_msgs::Point point(const Point2& p, double z) {
  geometry_msgs::Point q;
  q.x = p.x();
  q.y = p.y();
  q.z = z;
  return q;
}

}  // namespace

class MapPublisherNodelet : public nodelet::Nodelet {
 public:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    pnh.param<std::string>("frame_id", frame_id_, "map");
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, getName());
    updater_->setHardwareID("orchard_map");
    updater_->add("map", this, &MapPublisherNodelet::diagnose);

    std::string file;
    if (!pnh.getParam("map_file", file) || file.empty()) {
      error_ = "parameter ~map_file is not set (path to a map YAML file)";
    } else {
      try {
        map_ = OrchardMap::loadFile(file);
      } catch (const orchard_common::DataFileError& e) {
        error_ = e.what();
      }
    }
    if (!map_) {
      NODELET_ERROR_STREAM("orchard map not loaded: " << error_);
    } else {
      markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>("orchard_map/markers", 1, true);
      datum_pub_ = nh.advertise<sensor_msgs::NavSatFix>("orchard_map/datum", 1, true);
      markers_pub_.publish(buildMarkers());
      publishDatum();
      NODELET_INFO_STREAM("orchard map '"
                          << map_->name() << "' from " << file << ": " << map_->rows().size()
                          << " rows, " << map_->trees().size() << " trees, " << map_->zones().size()
                          << " zones");
    }
    timer_ = nh.createWallTimer(ros::WallDuration(1.0),
                                [this](const ros::WallTimerEvent&) { updater_->force_update(); });
  }

 private:
  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    if (!map_) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, error_);
      return;
    }
    stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "map loaded");
    stat.add("name", map_->name());
    stat.add("file", map_->source());
    stat.add("rows", map_->rows().size());
    stat.add("trees", map_->trees().size());
    stat.add("lanes", map_->lanes().size());
    stat.add("zones", map_->zones().size());
    stat.add("utm_zone", map_->datum().zone());
  }

  void publishDatum() {
    sensor_msgs::NavSatFix fix;
    fix.header.frame_id = frame_id_;
    fix.header.stamp = ros::Time::now();
    const GeoPoint g = map_->datum().mapToWgs84({0.0, 0.0});
    fix.latitude = g.latitude;
    fix.longitude = g.longitude;
    fix.altitude = 0.0;
    fix.status.status = sensor_msgs::NavSatStatus::STATUS_FIX;
    fix.position_covariance_type = sensor_msgs::NavSatFix::COVARIANCE_TYPE_UNKNOWN;
    datum_pub_.publish(fix);
  }

  visualization_msgs::Marker marker(const std::string& ns, int id, int type) const {
    visualization_msgs::Marker m;
    m.header.frame_id = frame_id_;
    m.ns = ns;
    m.id = id;
    m.type = type;
    m.action = visualization_msgs::Marker::ADD;
    m.pose.orientation.w = 1.0;
    m.scale.x = m.scale.y = m.scale.z = 1.0;
    m.frame_locked = false;
    return m;
  }

  visualization_msgs::MarkerArray buildMarkers() const {
    visualization_msgs::MarkerArray out;
    int id = 0;
    // Zones: filled, drawn lowest priority first so overlaps show the winning label on top.
    std::vector<const Zone*> zones;
    for (const auto& z : map_->zones()) zones.push_back(&z);
    std::stable_sort(zones.begin(), zones.end(), [](const Zone* a, const Zone* b) {
      return labelPriority(a->label) < labelPriority(b->label);
    });
    for (const Zone* z : zones) {
      auto fill = marker("zones", id++, visualization_msgs::Marker::TRIANGLE_LIST);
      const double zlevel = -0.05 + 0.01 * labelPriority(z->label);
      for (const auto& t : orchard_common::triangulate(z->polygon)) {
        for (int k : t) fill.points.push_back(point(z->polygon[k], zlevel));
      }
      fill.color = labelColour(z->label, 0.45f);
      out.markers.push_back(fill);
      auto outline = marker("zone_outlines", id++, visualization_msgs::Marker::LINE_STRIP);
      outline.scale.x = 0.15;
      for (const auto& p : z->polygon) outline.points.push_back(point(p, zlevel + 0.005));
      outline.points.push_back(point(z->polygon.front(), zlevel + 0.005));
      outline.color = labelColour(z->label, 0.9f);
      out.markers.push_back(outline);
    }
    for (const auto& a : map_->treatmentAreas()) {
      auto outline = marker("treatment_areas", id++, visualization_msgs::Marker::LINE_STRIP);
      outline.scale.x = 0.35;
      for (const auto& p : a.polygon) outline.points.push_back(point(p, 0.05));
      outline.points.push_back(point(a.polygon.front(), 0.05));
      outline.color = rgba(0.85f, 0.1f, 0.75f, 1.0f);
      out.markers.push_back(outline);
      auto text = marker("treatment_areas", id++, visualization_msgs::Marker::TEXT_VIEW_FACING);
      text.pose.position = point(a.polygon.front(), 2.0);
      text.scale.z = 1.5;
      text.text = a.name;
      text.color = outline.color;
      out.markers.push_back(text);
    }
    // Trees: one CUBE_LIST of trunks and one SPHERE_LIST of canopies per row.
    for (std::size_t ri = 0; ri < map_->rows().size(); ++ri) {
      const Row& r = map_->rows()[ri];
      auto trunks = marker("trunks", id++, visualization_msgs::Marker::CUBE_LIST);
      trunks.scale.x = trunks.scale.y = 2.0 * r.trunk_radius;
      trunks.scale.z = r.canopy_bottom + 0.3;
      trunks.color = rgba(0.45f, 0.30f, 0.15f, 1.0f);
      auto canopies = marker("canopies", id++, visualization_msgs::Marker::SPHERE_LIST);
      canopies.scale.x = canopies.scale.y = 2.0 * r.canopy_radius;
      canopies.scale.z = r.canopy_top - r.canopy_bottom;
      canopies.color = rgba(0.15f, 0.55f, 0.15f, 0.6f);
      for (const auto& t : map_->trees()) {
        if (t.row != ri) continue;
        trunks.points.push_back(point(t.position, 0.5 * trunks.scale.z));
        canopies.points.push_back(point(t.position, 0.5 * (r.canopy_bottom + r.canopy_top)));
      }
      out.markers.push_back(trunks);
      if (r.canopy_radius > 0.0) out.markers.push_back(canopies);
      auto label = marker("row_ids", id++, visualization_msgs::Marker::TEXT_VIEW_FACING);
      label.pose.position = point(r.start - 2.0 * r.direction(), 1.0);
      label.scale.z = 1.2;
      label.text = r.id;
      label.color = rgba(1.0f, 1.0f, 1.0f, 1.0f);
      out.markers.push_back(label);
    }
    // Fences, hedges, walls: vertical strips.
    for (const auto& s : map_->structures()) {
      auto wall = marker("structures", id++, visualization_msgs::Marker::TRIANGLE_LIST);
      for (std::size_t i = 0; i + 1 < s.points.size(); ++i) {
        const auto a0 = point(s.points[i], 0.0), b0 = point(s.points[i + 1], 0.0);
        const auto a1 = point(s.points[i], s.height), b1 = point(s.points[i + 1], s.height);
        wall.points.insert(wall.points.end(), {a0, b0, b1, a0, b1, a1});
      }
      wall.color = s.type == "hedge"  ? rgba(0.1f, 0.3f, 0.1f, 0.9f)
                   : s.type == "wall" ? rgba(0.6f, 0.3f, 0.25f, 0.9f)
                                      : rgba(0.75f, 0.75f, 0.8f, 0.7f);
      out.markers.push_back(wall);
      auto top = marker("structures", id++, visualization_msgs::Marker::LINE_STRIP);
      top.scale.x = 0.4;  // visible from above, where the wall itself is edge-on
      for (const auto& p : s.points) top.points.push_back(point(p, s.height));
      top.color = wall.color;
      top.color.a = 1.0f;
      out.markers.push_back(top);
    }
    return out;
  }

  std::string frame_id_;
  std::optional<OrchardMap> map_;
  std::string error_;
  ros::Publisher markers_pub_;
  ros::Publisher datum_pub_;
  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer timer_;
};

}  // namespace orchard_map

PLUGINLIB_EXPORT_CLASS(orchard_map::MapPublisherNodelet, nodelet::Nodelet)
