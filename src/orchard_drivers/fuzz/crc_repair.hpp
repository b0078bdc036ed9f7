// Shared by the LMS-200 fuzz targets' custom mutators: recompute the CRC of every plausible
// telegram (STX, a length within bounds, room for the CRC) in data[start, size), so that
// mutated telegram contents get past the framer's CRC check and reach the decoders.
#pragma once

#include <cstddef>
#include <cstdint>

#include "orchard_drivers/lms200_protocol.hpp"

inline void repairLms200Crcs(std::uint8_t* data, std::size_t size, std::size_t start) {
  using namespace orchard_drivers::lms200;
  std::size_t i = start;
  while (i + kHeaderSize <= size) {
    const std::size_t length = data[i + 2] | (data[i + 3] << 8);
    const std::size_t end = i + kHeaderSize + length;
    if (data[i] != kStx || length == 0 || length > kMaxLength || end + kCrcSize > size) {
      ++i;
      continue;
    }
    const std::uint16_t crc = crc16(data + i, kHeaderSize + length);
    data[end] = static_cast<std::uint8_t>(crc & 0xFFu);
    data[end + 1] = static_cast<std::uint8_t>(crc >> 8);
    i = end + kCrcSize;
  }
}
