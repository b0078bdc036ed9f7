#include "orchard_drivers/lms200_emulator.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace orchard_drivers {
namespace lms200 {

Lms200Emulator::Lms200Emulator() : Lms200Emulator(Options{}) {}

Lms200Emulator::Lms200Emulator(const Options& options)
    : options_(options),
      decoder_(kHostAddress),
      baud_(options.baud),
      streaming_(options.streaming),
      angle_(options.angle_deg),
      resolution_(options.resolution_centideg),
      config_(options.config) {
  const bool variant_ok =
      (angle_ == 180 && (resolution_ == 50 || resolution_ == 100)) ||
      (angle_ == 100 && (resolution_ == 25 || resolution_ == 50 || resolution_ == 100));
  if (!variant_ok) {
    throw std::invalid_argument("LMS-200 emulator: variant " + std::to_string(angle_) + " deg / " +
                                std::to_string(resolution_) +
                                " centideg is not one the scanner has");
  }
  if (!baudModeByte(baud_)) {
    throw std::invalid_argument("LMS-200 emulator: baud " + std::to_string(baud_) +
                                " is not one the scanner has");
  }
}

Unit Lms200Emulator::unit() const {
  return config_.measuringUnits() == Configuration::kUnitsMm ? Unit::kMillimetre
                                                             : Unit::kCentimetre;
}

Bytes Lms200Emulator::onHostBytes(const std::uint8_t* data, std::size_t n) {
  Bytes out;
  for (const DecoderEvent& e : decoder_.feed(data, n)) {
    if (e.type != DecoderEvent::Type::kTelegram) continue;
    ++requests_;
    Bytes r = reply(e.telegram);
    out.insert(out.end(), r.begin(), r.end());
  }
  return out;
}

Bytes Lms200Emulator::reply(const Telegram& t) {
  HostRequest req;
  try {
    req = decodeHostRequest(t);
  } catch (const ProtocolError&) {
    ++naks_;
    return {kNak};
  }
  Bytes out{kAck};
  Bytes telegram;
  switch (req.kind) {
    case HostRequest::Kind::kModeChange: {
      std::uint8_t result = 0x00;
      if (req.mode == mode::kInstallation) {
        if (req.password == options_.password) {
          installation_ = true;
        } else {
          result = 0x01;  // wrong password
        }
      } else if (req.mode == mode::kContinuousAll) {
        streaming_ = true;
        installation_ = false;
      } else if (req.mode == mode::kStopContinuous) {
        streaming_ = false;
      } else if (unsigned b = baudFromModeByte(req.mode)) {
        telegram = encodeModeReply(result);  // replied at the old rate, then switched
        baud_ = b;
      } else {
        result = 0x02;
      }
      if (telegram.empty()) telegram = encodeModeReply(result);
      break;
    }
    case HostRequest::Kind::kSetVariant: {
      const bool ok = (req.angle_deg == 180 &&
                       (req.resolution_centideg == 50 || req.resolution_centideg == 100)) ||
                      (req.angle_deg == 100 &&
                       (req.resolution_centideg == 25 || req.resolution_centideg == 50 ||
                        req.resolution_centideg == 100));
      if (ok) {
        angle_ = req.angle_deg;
        resolution_ = req.resolution_centideg;
      }
      telegram = encodeVariantReply(ok, angle_, resolution_);
      break;
    }
    case HostRequest::Kind::kReadConfig:
      telegram = encodeReadConfigReply(config_);
      break;
    case HostRequest::Kind::kSetConfig: {
      // The configuration can only be written in installation mode.
      const bool ok = installation_;
      if (ok) config_ = req.config;
      telegram = encodeSetConfigReply(ok, config_);
      break;
    }
    case HostRequest::Kind::kOther:
      ++naks_;
      return {kNak};
  }
  out.insert(out.end(), telegram.begin(), telegram.end());
  return out;
}

std::optional<Bytes> Lms200Emulator::scanTelegram(const std::vector<float>& ranges_m) const {
  if (!streaming_ || ranges_m.empty()) return std::nullopt;
  const std::size_t n = beams();
  std::vector<float> values(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t j = n == 1 ? 0
                                 : static_cast<std::size_t>(std::lround(
                                       static_cast<double>(i) * (ranges_m.size() - 1) / (n - 1)));
    values[i] = ranges_m[j];
  }
  EncodeOptions o;
  o.unit = unit();
  return encodeMeasuredValues(values, o);
}

}  // namespace lms200
}  // namespace orchard_drivers
