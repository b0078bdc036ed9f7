// Pairs GNSS fixes with the fix quality of the status message of their own stamp (ROS-free;
// used by the localiser nodelet). A GNSS driver publishes the position (sensor_msgs/NavSatFix)
// and its quality (orchard_msgs/GnssStatus) with one stamp on two topics, and a subscriber may
// receive either first: a fix taken with the last quality received gets the previous fix's
// at every change of quality (the first RTK-fixed fix after RTK float would be fused as
// float, and start no new GNSS error process in the filter).
//
// A fix is released with the quality of the status of its stamp. Without it, the fix waits
// until a message (fix or status) stamped `wait` seconds later arrives, and then goes with
// the latest quality received (counted: unpaired()). A message stamped before the fix (a
// time jump back) releases it at once. Without any status received yet, fixes go at once
// with quality -1 (the caller falls back to what the fix itself says).
#pragma once

#include <cstddef>
#include <deque>
#include <utility>
#include <vector>

namespace orchard_localisation {

template <typename Fix>
class FixQualityPairing {
 public:
  explicit FixQualityPairing(double wait = 0.3, std::size_t memory = 50)
      : wait_(wait), memory_(memory) {}

  void addStatus(double stamp, int quality) {
    statuses_.emplace_back(stamp, quality);
    while (statuses_.size() > memory_) statuses_.pop_front();
    latest_quality_ = quality;
    latest_stamp_ = stamp;
  }

  void addFix(double stamp, Fix fix) {
    pending_.emplace_back(stamp, std::move(fix));
    latest_stamp_ = stamp;
  }

  /// The fixes that can go now, in arrival order, each with its quality.
  std::vector<std::pair<Fix, int>> release() {
    std::vector<std::pair<Fix, int>> out;
    while (!pending_.empty()) {
      const double stamp = pending_.front().first;
      int quality = -1;
      bool paired = false;
      for (auto it = statuses_.rbegin(); it != statuses_.rend() && !paired; ++it)
        if (it->first == stamp) {
          quality = it->second;
          paired = true;
        }
      if (!paired && !statuses_.empty()) {
        const double waited = latest_stamp_ - stamp;
        if (waited >= 0.0 && waited < wait_) break;  // its status may still come
        quality = latest_quality_;
        ++unpaired_;
      }
      out.emplace_back(std::move(pending_.front().second), quality);
      pending_.pop_front();
    }
    return out;
  }

  /// Fixes released without the status of their stamp.
  long unpaired() const { return unpaired_; }
  std::size_t waiting() const { return pending_.size(); }

 private:
  double wait_;
  std::size_t memory_;
  std::deque<std::pair<double, int>> statuses_;
  std::deque<std::pair<double, Fix>> pending_;
  int latest_quality_ = -1;
  double latest_stamp_ = 0.0;
  long unpaired_ = 0;
};

}  // namespace orchard_localisation
