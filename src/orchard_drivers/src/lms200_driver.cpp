#include "orchard_drivers/lms200_driver.hpp"

#include <algorithm>

namespace orchard_drivers {
namespace lms200 {

namespace {
constexpr double kMirrorHz = 75.0;
constexpr double kStreamSilenceS = 1.0;  // configured scanner silent this long: start over
}  // namespace

std::string validate(const DriverConfig& c) {
  if (!baudModeByte(c.baud)) {
    return "baud = " + std::to_string(c.baud) + ": the LMS-200 supports 9600, 19200, 38400, 500000";
  }
  if (c.angle_deg != 180 && c.angle_deg != 100) {
    return "angle = " + std::to_string(c.angle_deg) + ": must be 180 or 100 deg";
  }
  const unsigned r = c.resolution_centideg;
  if (!(r == 100 || r == 50 || (r == 25 && c.angle_deg == 100))) {
    return "resolution = " + std::to_string(r / 100.0) +
           " deg: must be 1 or 0.5 (0.25 only with 100 deg)";
  }
  if (c.password.size() != 8) return "password = '" + c.password + "': must have 8 characters";
  if (!(c.reply_timeout_s > 0.0) || !(c.config_timeout_s > 0.0)) return "timeouts must be > 0";
  if (c.retries < 1) return "retries = " + std::to_string(c.retries) + ": must be >= 1";
  return "";
}

const char* stateName(DriverState s) {
  switch (s) {
    case DriverState::kDetectingBaud:
      return "detecting baud rate";
    case DriverState::kSwitchingBaud:
      return "switching baud rate";
    case DriverState::kInstallationMode:
      return "entering installation mode";
    case DriverState::kReadingConfig:
      return "reading configuration";
    case DriverState::kWritingConfig:
      return "writing configuration";
    case DriverState::kSettingVariant:
      return "setting angular variant";
    case DriverState::kStartingStream:
      return "requesting continuous output";
    case DriverState::kStreaming:
      return "streaming";
    case DriverState::kBackoff:
      return "waiting to retry";
  }
  return "unknown";
}

Lms200Driver::Lms200Driver(const DriverConfig& config)
    : config_(config), decoder_(kSensorAddress), baud_(config.baud) {
  for (unsigned b : {config.baud, 9600u, 38400u, 19200u}) {
    if (std::find(candidates_.begin(), candidates_.end(), b) == candidates_.end()) {
      candidates_.push_back(b);
    }
  }
}

std::vector<Action> Lms200Driver::start(double now) {
  decoder_.reset();
  last_scan_ = now;
  if (!config_.configure) {
    state_ = DriverState::kStreaming;
    baud_ = config_.baud;
    return {Action{Action::Type::kSetBaud, {}, baud_}};
  }
  candidate_ = 0;
  return enter(DriverState::kDetectingBaud, now);
}

std::vector<Action> Lms200Driver::request(Bytes bytes, double now, double timeout) {
  last_request_ = std::move(bytes);
  timeout_ = timeout;
  deadline_ = now + timeout;
  acked_ = false;
  return {Action{Action::Type::kSend, last_request_, 0}};
}

std::vector<Action> Lms200Driver::enter(DriverState s, double now) {
  state_ = s;
  attempts_ = 0;
  const double t = config_.reply_timeout_s;
  switch (s) {
    case DriverState::kDetectingBaud: {
      baud_ = candidates_[candidate_];
      decoder_.reset();
      std::vector<Action> a{Action{Action::Type::kSetBaud, {}, baud_}};
      auto r = request(requestStopContinuousOutput(), now, t);
      a.insert(a.end(), r.begin(), r.end());
      return a;
    }
    case DriverState::kSwitchingBaud:
      return request(requestBaudRate(config_.baud), now, t);
    case DriverState::kInstallationMode:
      return request(requestInstallationMode(config_.password), now, t);
    case DriverState::kReadingConfig:
      return request(requestReadConfiguration(), now, t);
    case DriverState::kWritingConfig:
      return request(requestConfiguration(read_config_.forMillimetres8m()), now,
                     config_.config_timeout_s);
    case DriverState::kSettingVariant:
      return request(requestVariant(config_.angle_deg, config_.resolution_centideg), now, t);
    case DriverState::kStartingStream:
      return request(requestContinuousOutput(), now, t);
    case DriverState::kStreaming:
      last_scan_ = now;
      return {};
    case DriverState::kBackoff:
      deadline_ = now + config_.restart_backoff_s;
      return {};
  }
  return {};
}

std::vector<Action> Lms200Driver::retry(double now) {
  if (++attempts_ < config_.retries) {
    deadline_ = now + timeout_;
    acked_ = false;
    return {Action{Action::Type::kSend, last_request_, 0}};
  }
  if (state_ == DriverState::kDetectingBaud && candidate_ + 1 < candidates_.size()) {
    ++candidate_;
    return enter(DriverState::kDetectingBaud, now);
  }
  ++stats_.restarts;
  return enter(DriverState::kBackoff, now);
}

std::vector<Action> Lms200Driver::onTick(double now) {
  switch (state_) {
    case DriverState::kStreaming:
      if (config_.configure && now - last_scan_ > kStreamSilenceS) {
        ++stats_.restarts;  // scanner reset or replugged: it is back at 9600 and silent
        candidate_ = 0;
        return enter(DriverState::kDetectingBaud, now);
      }
      return {};
    case DriverState::kBackoff:
      if (now < deadline_) return {};
      candidate_ = 0;
      return enter(DriverState::kDetectingBaud, now);
    default:
      if (now < deadline_) return {};
      ++stats_.timeouts;
      return retry(now);
  }
}

std::vector<Action> Lms200Driver::onBytes(const std::uint8_t* data, std::size_t n, double now,
                                          std::vector<DecodedScan>& scans) {
  std::vector<Action> actions;
  for (const DecoderEvent& e : decoder_.feed(data, n)) {
    std::vector<Action> a;
    if (e.type == DecoderEvent::Type::kAck) {
      acked_ = true;
    } else if (e.type == DecoderEvent::Type::kNak) {
      ++stats_.naks;
      if (state_ != DriverState::kStreaming && state_ != DriverState::kBackoff) a = retry(now);
    } else {
      a = onTelegram(e.telegram, now, scans);
    }
    actions.insert(actions.end(), a.begin(), a.end());
  }
  return actions;
}

void Lms200Driver::decodeScan(const Telegram& t, std::vector<DecodedScan>& scans) {
  DecodeOptions o;
  if (config_.configure) {
    o.angle_deg = config_.angle_deg;
    o.resolution_centideg = config_.resolution_centideg;
  }
  try {
    DecodedScan d;
    d.values = decodeMeasuredValues(t, o);
    const double bytes = static_cast<double>(kHeaderSize + kCrcSize + 1 + t.data.size());
    const double turns =
        d.values.angle_deg / 360.0 + (d.values.resolution_centideg < 100 ? 1.0 : 0.0);
    d.age_s = bytes * 10.0 / baud_ + turns / kMirrorHz;
    scans.push_back(std::move(d));
    ++stats_.scans;
  } catch (const ProtocolError&) {
    ++stats_.bad_telegrams;
  }
}

std::vector<Action> Lms200Driver::onTelegram(const Telegram& t, double now,
                                             std::vector<DecodedScan>& scans) {
  if (t.command == cmd::kMeasuredValues) {
    if (state_ == DriverState::kStreaming) {
      last_scan_ = now;
      decodeScan(t, scans);
    }
    return {};  // while configuring, streamed values are expected noise until the stop
  }
  try {
    switch (state_) {
      case DriverState::kDetectingBaud:
        if (t.command == cmd::kModeReply) {
          return enter(
              baud_ == config_.baud ? DriverState::kInstallationMode : DriverState::kSwitchingBaud,
              now);
        }
        break;
      case DriverState::kSwitchingBaud:
        if (t.command == cmd::kModeReply && decodeModeReply(t).result == 0) {
          baud_ = config_.baud;
          decoder_.reset();
          std::vector<Action> a{Action{Action::Type::kSetBaud, {}, baud_}};
          auto r = enter(DriverState::kInstallationMode, now);
          a.insert(a.end(), r.begin(), r.end());
          return a;
        }
        break;
      case DriverState::kInstallationMode:
        if (t.command == cmd::kModeReply) {
          if (decodeModeReply(t).result == 0) return enter(DriverState::kReadingConfig, now);
          ++stats_.restarts;  // wrong password: retrying the same one cannot help
          return enter(DriverState::kBackoff, now);
        }
        break;
      case DriverState::kReadingConfig:
        if (t.command == cmd::kReadConfigReply) {
          read_config_ = decodeConfigReply(t).config;
          return enter(DriverState::kWritingConfig, now);
        }
        break;
      case DriverState::kWritingConfig:
        if (t.command == cmd::kSetConfigReply) {
          if (decodeConfigReply(t).accepted) return enter(DriverState::kSettingVariant, now);
          ++stats_.restarts;
          return enter(DriverState::kBackoff, now);
        }
        break;
      case DriverState::kSettingVariant:
        if (t.command == cmd::kVariantReply) {
          const auto v = decodeVariantReply(t);
          if (v.accepted && v.angle_deg == config_.angle_deg &&
              v.resolution_centideg == config_.resolution_centideg) {
            return enter(DriverState::kStartingStream, now);
          }
          ++stats_.restarts;
          return enter(DriverState::kBackoff, now);
        }
        break;
      case DriverState::kStartingStream:
        if (t.command == cmd::kModeReply && decodeModeReply(t).result == 0) {
          return enter(DriverState::kStreaming, now);
        }
        break;
      case DriverState::kStreaming:
      case DriverState::kBackoff:
        break;
    }
  } catch (const ProtocolError&) {
    ++stats_.bad_telegrams;
    return retry(now);
  }
  ++stats_.unexpected;
  return {};
}

}  // namespace lms200
}  // namespace orchard_drivers
