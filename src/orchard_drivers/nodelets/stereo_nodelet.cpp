// Thin nodelet: stereo point cloud on stereo/points (frame ~frame_id, default stereo_link).
//
// ~mode "sgbm": synchronises left/right rectified images and camera infos, matches them with
// the core StereoMatcher (OpenCV StereoSGBM) and reprojects with Q from the CameraInfo P
// matrices. ~mode "passthrough": takes a vendor cloud (~input), checks its x, y, z FLOAT32
// fields, re-frames it and applies ~max_range. Parameter errors name parameter and value,
// are logged and reported on /diagnostics as ERROR; the nodelet then stays idle.
#include <cv_bridge/cv_bridge.h>
#include <diagnostic_updater/diagnostic_updater.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/PointCloud2.h>
#include <sensor_msgs/point_cloud2_iterator.h>

#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <optional>
#include <pluginlib/class_list_macros.hpp>
#include <sstream>
#include <stdexcept>
#include <string>

#include "orchard_drivers/stereo_matcher.hpp"

namespace orchard_drivers {

namespace {

using sensor_msgs::CameraInfo;
using sensor_msgs::Image;
using ApproxPolicy =
    message_filters::sync_policies::ApproximateTime<Image, Image, CameraInfo, CameraInfo>;
using ExactPolicy = message_filters::sync_policies::ExactTime<Image, Image, CameraInfo, CameraInfo>;

// Reads an optional parameter; a parameter of the wrong type is an error, not a default.
template <typename T>
void readParam(const ros::NodeHandle& pnh, const std::string& name, T& value, const char* type) {
  if (!pnh.hasParam(name)) return;
  if (!pnh.getParam(name, value)) {
    XmlRpc::XmlRpcValue raw;
    pnh.getParam(name, raw);
    throw std::invalid_argument("parameter ~" + name + " = " + raw.toXml() + ": expected " + type);
  }
}

const char* typeName(std::uint8_t t) {
  switch (t) {
    case sensor_msgs::PointField::INT8:
      return "INT8";
    case sensor_msgs::PointField::UINT8:
      return "UINT8";
    case sensor_msgs::PointField::INT16:
      return "INT16";
    case sensor_msgs::PointField::UINT16:
      return "UINT16";
    case sensor_msgs::PointField::INT32:
      return "INT32";
    case sensor_msgs::PointField::UINT32:
      return "UINT32";
    case sensor_msgs::PointField::FLOAT32:
      return "FLOAT32";
    case sensor_msgs::PointField::FLOAT64:
      return "FLOAT64";
  }
  return "unknown";
}

}  // namespace

class StereoNodelet : public nodelet::Nodelet {
 public:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    // Status name "<private namespace without the leading />: stereo", e.g. "stereo: stereo".
    updater_ = std::make_unique<diagnostic_updater::Updater>(nh, pnh, pnh.getNamespace());
    updater_->setHardwareID("stereo");
    updater_->add("stereo", this, &StereoNodelet::diagnose);
    diag_timer_ = nh.createWallTimer(ros::WallDuration(0.5), [this](const ros::WallTimerEvent&) {
      updater_->update();  // publishes at ~diagnostic_period (default 1 s)
    });
    try {
      configure(nh, pnh);
    } catch (const std::invalid_argument& e) {
      std::lock_guard<std::mutex> lock(mutex_);
      config_error_ = pnh.getNamespace() + ": " + e.what();
      NODELET_ERROR_STREAM("stereo nodelet not started: " << config_error_);
    }
  }

 private:
  void configure(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    readParam(pnh, "mode", mode_, "a string");
    readParam(pnh, "frame_id", frame_id_, "a string");
    if (frame_id_.empty())
      throw std::invalid_argument("parameter ~frame_id = '': must not be empty");
    StereoParams p;
    readParam(pnh, "min_disparity", p.min_disparity, "an int [px]");
    readParam(pnh, "num_disparities", p.num_disparities, "an int [px]");
    readParam(pnh, "block_size", p.block_size, "an int [px]");
    readParam(pnh, "P1", p.p1, "an int");
    readParam(pnh, "P2", p.p2, "an int");
    readParam(pnh, "uniqueness_ratio", p.uniqueness_ratio, "an int [%]");
    readParam(pnh, "speckle_window_size", p.speckle_window_size, "an int [px]");
    readParam(pnh, "speckle_range", p.speckle_range, "an int [px]");
    readParam(pnh, "disp12_max_diff", p.disp12_max_diff, "an int [px]");
    readParam(pnh, "max_range", p.max_range, "a double [m]");
    readParam(pnh, "pixel_step", p.pixel_step, "an int");
    std::string sgbm_mode = toString(p.mode);
    readParam(pnh, "sgbm_mode", sgbm_mode, "a string");
    int queue_size = 5;
    readParam(pnh, "queue_size", queue_size, "an int");
    if (queue_size < 1) {
      throw std::invalid_argument("parameter ~queue_size = " + std::to_string(queue_size) +
                                  ": must be >= 1");
    }
    try {
      p.mode = parseSgbmMode(sgbm_mode);
    } catch (const std::invalid_argument&) {
      throw std::invalid_argument("parameter ~sgbm_mode = '" + sgbm_mode +
                                  "': not one of SGBM, HH, 3WAY");
    }
    // The core names the field, which is the private parameter of the same name (~P1, ~P2).
    matcher_.emplace(p);

    if (mode_ == "sgbm") {
      std::string left = "stereo/left/image_rect", right = "stereo/right/image_rect";
      std::string left_info = "stereo/left/camera_info", right_info = "stereo/right/camera_info";
      bool approximate = true;
      readParam(pnh, "left_image", left, "a string");
      readParam(pnh, "right_image", right, "a string");
      readParam(pnh, "left_info", left_info, "a string");
      readParam(pnh, "right_info", right_info, "a string");
      readParam(pnh, "approximate_sync", approximate, "a bool");
      pub_ = nh.advertise<sensor_msgs::PointCloud2>("stereo/points", 2);
      left_sub_.subscribe(nh, left, queue_size);
      right_sub_.subscribe(nh, right, queue_size);
      left_info_sub_.subscribe(nh, left_info, queue_size);
      right_info_sub_.subscribe(nh, right_info, queue_size);
      left_sub_.registerCallback(&StereoNodelet::countLeft, this);
      if (approximate) {
        approx_ = std::make_unique<message_filters::Synchronizer<ApproxPolicy>>(
            ApproxPolicy(queue_size), left_sub_, right_sub_, left_info_sub_, right_info_sub_);
        approx_->registerCallback(&StereoNodelet::onImages, this);
      } else {
        exact_ = std::make_unique<message_filters::Synchronizer<ExactPolicy>>(
            ExactPolicy(queue_size), left_sub_, right_sub_, left_info_sub_, right_info_sub_);
        exact_->registerCallback(&StereoNodelet::onImages, this);
      }
      NODELET_INFO_STREAM("stereo: SGBM ("
                          << toString(p.mode) << ", disparities " << p.min_disparity << ".."
                          << p.min_disparity + p.num_disparities - 1 << ") on "
                          << left_sub_.getTopic() << ", " << right_sub_.getTopic() << " -> "
                          << pub_.getTopic() << " in " << frame_id_);
    } else if (mode_ == "passthrough") {
      std::string input = "stereo/vendor_points";
      readParam(pnh, "input", input, "a string");
      readParam(pnh, "input_optical", input_optical_, "a bool");
      pub_ = nh.advertise<sensor_msgs::PointCloud2>("stereo/points", 2);
      cloud_sub_ = nh.subscribe(input, queue_size, &StereoNodelet::onCloud, this);
      NODELET_INFO_STREAM("stereo: pass-through of " << cloud_sub_.getTopic() << " -> "
                                                     << pub_.getTopic() << " in " << frame_id_);
    } else {
      throw std::invalid_argument("parameter ~mode = '" + mode_ +
                                  "': not one of sgbm, passthrough");
    }
  }

  void countLeft(const sensor_msgs::ImageConstPtr&) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++left_received_;
  }

  void fail(const std::string& what) {
    ++failed_;
    last_error_ = what;
    NODELET_WARN_STREAM_THROTTLE(5.0, "stereo: " << what);
  }

  void onImages(const sensor_msgs::ImageConstPtr& left, const sensor_msgs::ImageConstPtr& right,
                const sensor_msgs::CameraInfoConstPtr& left_info,
                const sensor_msgs::CameraInfoConstPtr& right_info) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++synced_;
    const ros::WallTime start = ros::WallTime::now();
    std::vector<cv::Point3f> points;
    try {
      for (const auto* info : {left_info.get(), right_info.get()}) {
        const Image& img = info == left_info.get() ? *left : *right;
        if ((info->width != 0 && info->width != img.width) ||
            (info->height != 0 && info->height != img.height)) {
          std::ostringstream s;
          s << (info == left_info.get() ? "left" : "right") << " camera_info is " << info->width
            << "x" << info->height << " but its image is " << img.width << "x" << img.height;
          throw std::invalid_argument(s.str());
        }
      }
      // Q from the rectified projection matrices: P = [fx 0 cx Tx; 0 fy cy 0; 0 0 1 0] with
      // Tx = -fx * baseline for the right camera (REP-104 / sensor_msgs/CameraInfo).
      const auto& pl = left_info->P;
      const auto& pr = right_info->P;
      if (pr[0] <= 0) {
        throw std::invalid_argument("right camera_info P[0] (fx) = " + std::to_string(pr[0]) +
                                    ": must be > 0");
      }
      const double baseline = (pl[3] - pr[3]) / pr[0];
      cv::Matx44d q;
      try {
        q = makeReprojectionMatrix(pl[0], pl[5], pl[2], pl[6], baseline, pr[2]);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(std::string("camera_info P matrices: ") + e.what() +
                                    " (baseline = (P_left[3] - P_right[3]) / P_right[0])");
      }
      const cv_bridge::CvImageConstPtr l = cv_bridge::toCvShare(left, "mono8");
      const cv_bridge::CvImageConstPtr r = cv_bridge::toCvShare(right, "mono8");
      points = matcher_->cloud(l->image, r->image, q);
    } catch (const cv_bridge::Exception& e) {
      fail(std::string("image conversion to mono8: ") + e.what());
      return;
    } catch (const std::invalid_argument& e) {
      fail(e.what());
      return;
    } catch (const cv::Exception& e) {
      fail(std::string("OpenCV: ") + e.what());
      return;
    }
    sensor_msgs::PointCloud2 cloud;
    cloud.header.stamp = left->header.stamp;
    cloud.header.frame_id = frame_id_;
    sensor_msgs::PointCloud2Modifier mod(cloud);
    mod.setPointCloud2FieldsByString(1, "xyz");
    mod.resize(points.size());
    sensor_msgs::PointCloud2Iterator<float> x(cloud, "x"), y(cloud, "y"), z(cloud, "z");
    for (const auto& p : points) {
      *x = p.x;
      *y = p.y;
      *z = p.z;
      ++x;
      ++y;
      ++z;
    }
    cloud.height = 1;
    cloud.width = static_cast<std::uint32_t>(points.size());
    cloud.is_dense = true;
    pub_.publish(cloud);
    account(start, points.size());
  }

  // Checks one of the x, y, z fields; returns its offset.
  static std::uint32_t xyzOffset(const sensor_msgs::PointCloud2& c, const std::string& name) {
    for (const auto& f : c.fields) {
      if (f.name != name) continue;
      if (f.datatype != sensor_msgs::PointField::FLOAT32 || f.count != 1) {
        std::ostringstream s;
        s << "input cloud field '" << name << "' has datatype " << int(f.datatype) << " ("
          << typeName(f.datatype) << ") count " << f.count << ", expected FLOAT32 count 1";
        throw std::invalid_argument(s.str());
      }
      if (f.offset + 4 > c.point_step) {
        throw std::invalid_argument("input cloud field '" + name + "' offset " +
                                    std::to_string(f.offset) + " beyond point_step " +
                                    std::to_string(c.point_step));
      }
      return f.offset;
    }
    throw std::invalid_argument("input cloud has no field '" + name + "' (needs x, y, z FLOAT32)");
  }

  void onCloud(const sensor_msgs::PointCloud2ConstPtr& in) {
    std::lock_guard<std::mutex> lock(mutex_);
    ++synced_;
    const ros::WallTime start = ros::WallTime::now();
    std::uint32_t ox = 0, oy = 0, oz = 0;
    const std::size_t n = static_cast<std::size_t>(in->width) * in->height;
    try {
      ox = xyzOffset(*in, "x");
      oy = xyzOffset(*in, "y");
      oz = xyzOffset(*in, "z");
      if (in->is_bigendian) throw std::invalid_argument("input cloud is_bigendian = true");
      if (static_cast<std::size_t>(in->row_step) * in->height != in->data.size() ||
          static_cast<std::size_t>(in->point_step) * in->width > in->row_step) {
        std::ostringstream s;
        s << "input cloud data size " << in->data.size() << " does not match width " << in->width
          << ", height " << in->height << ", point_step " << in->point_step << ", row_step "
          << in->row_step;
        throw std::invalid_argument(s.str());
      }
    } catch (const std::invalid_argument& e) {
      fail(e.what());
      return;
    }
    sensor_msgs::PointCloud2 out;
    out.header.stamp = in->header.stamp;
    out.header.frame_id = frame_id_;
    out.fields = in->fields;
    out.point_step = in->point_step;
    out.is_bigendian = false;
    out.height = 1;
    out.data.resize(n * in->point_step);
    std::size_t kept = 0;
    const double max_range = matcher_->params().max_range;
    for (std::uint32_t row = 0; row < in->height; ++row) {
      for (std::uint32_t col = 0; col < in->width; ++col) {
        const std::uint8_t* src = &in->data[row * in->row_step + col * in->point_step];
        cv::Point3f p;
        std::memcpy(&p.x, src + ox, 4);
        std::memcpy(&p.y, src + oy, 4);
        std::memcpy(&p.z, src + oz, 4);
        if (input_optical_) p = opticalToBody(p);
        if (!withinRange(p, max_range)) continue;
        std::uint8_t* dst = &out.data[kept * out.point_step];
        std::memcpy(dst, src, out.point_step);
        std::memcpy(dst + ox, &p.x, 4);
        std::memcpy(dst + oy, &p.y, 4);
        std::memcpy(dst + oz, &p.z, 4);
        ++kept;
      }
    }
    out.data.resize(kept * out.point_step);
    out.width = static_cast<std::uint32_t>(kept);
    out.row_step = out.width * out.point_step;
    out.is_dense = true;  // non-finite points fail the range test
    pub_.publish(out);
    account(start, kept);
  }

  void account(const ros::WallTime& start, std::size_t points) {
    ++published_;
    ++window_frames_;
    window_time_s_ += (ros::WallTime::now() - start).toSec();
    last_points_ = points;
  }

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat) {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::WallTime now = ros::WallTime::now();
    const double dt = window_start_.isZero() ? 0.0 : (now - window_start_).toSec();
    const double rate = dt > 0 ? window_frames_ / dt : 0.0;
    const double per_frame_ms = window_frames_ > 0 ? 1e3 * window_time_s_ / window_frames_ : 0.0;
    stat.add("mode", mode_);
    stat.add("frame_id", frame_id_);
    stat.add("rate [Hz]", rate);
    stat.add("time per frame [ms]", per_frame_ms);
    stat.add("points per cloud", last_points_);
    stat.add("published", published_);
    // In sgbm mode a left image that never found its partners (or came while the previous pair
    // was still being matched) is dropped.
    const long dropped = mode_ == "sgbm" && left_received_ > synced_ ? left_received_ - synced_ : 0;
    stat.add("dropped frames", dropped);
    stat.add("failed frames", failed_);
    stat.add("last error", last_error_);
    if (!config_error_.empty()) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, config_error_);
    } else if (failed_ > failed_reported_) {
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::ERROR, "%ld failed frames: %s",
                    failed_ - failed_reported_, last_error_.c_str());
    } else if (published_ == 0) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no cloud yet");
    } else if (window_frames_ == 0) {
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "no cloud in the last period");
    } else {
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "publishing");
    }
    failed_reported_ = failed_;
    window_start_ = now;
    window_frames_ = 0;
    window_time_s_ = 0.0;
  }

  std::unique_ptr<diagnostic_updater::Updater> updater_;
  ros::WallTimer diag_timer_;
  ros::Publisher pub_;
  ros::Subscriber cloud_sub_;
  message_filters::Subscriber<Image> left_sub_, right_sub_;
  message_filters::Subscriber<CameraInfo> left_info_sub_, right_info_sub_;
  std::unique_ptr<message_filters::Synchronizer<ApproxPolicy>> approx_;
  std::unique_ptr<message_filters::Synchronizer<ExactPolicy>> exact_;
  std::optional<StereoMatcher> matcher_;
  std::string mode_ = "sgbm";
  std::string frame_id_ = "stereo_link";
  bool input_optical_ = false;

  std::mutex mutex_;
  std::string config_error_, last_error_;
  long left_received_ = 0, synced_ = 0, published_ = 0, failed_ = 0, failed_reported_ = 0;
  long window_frames_ = 0;
  double window_time_s_ = 0.0;
  ros::WallTime window_start_;
  std::size_t last_points_ = 0;
};

}  // namespace orchard_drivers

PLUGINLIB_EXPORT_CLASS(orchard_drivers::StereoNodelet, nodelet::Nodelet)
