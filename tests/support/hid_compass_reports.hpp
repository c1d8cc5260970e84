#pragma once
// HID compass reports and descriptors written byte by byte from docs/compass.md, for the
// unit tests and the uhid guest test: the test's own encoder, not the decoder's.

#include <cstdint>
#include <vector>

namespace touchline::testing {

// The touchline vendor report: id 0x54, sequence, status, heading (u16 LE, hundredths of a
// degree), magnetometer X, Y, Z (i16 LE, 0.1 uT).
inline std::vector<std::uint8_t> touchline_report(std::uint8_t sequence, std::uint8_t status, std::uint16_t hundredths,
                                                  std::int16_t x = 0, std::int16_t y = 0, std::int16_t z = 0) {
  auto le = [](std::int16_t v) {
    const auto u = static_cast<std::uint16_t>(v);
    return std::vector<std::uint8_t>{static_cast<std::uint8_t>(u & 0xFF), static_cast<std::uint8_t>(u >> 8)};
  };
  std::vector<std::uint8_t> r{0x54, sequence, status, static_cast<std::uint8_t>(hundredths & 0xFF),
                              static_cast<std::uint8_t>(hundredths >> 8)};
  for (std::int16_t v : {x, y, z}) {
    const auto b = le(v);
    r.insert(r.end(), b.begin(), b.end());
  }
  return r;
}
inline constexpr std::uint8_t kHeadingValidHigh = 0x83;  // heading valid, accuracy high
inline constexpr std::uint8_t kAllValidHigh = 0xC3;      // heading and magnetometer valid, high

// The touchline layout's own report descriptor, as a device following it would declare it:
// vendor page 0xFF00, one input report 0x54 of 10 bytes.
inline std::vector<std::uint8_t> touchline_descriptor() {
  return {0x06, 0x00, 0xFF,  // Usage Page (vendor 0xFF00)
          0x09, 0x01,        // Usage (1)
          0xA1, 0x01,        // Collection (Application)
          0x85, 0x54,        //   Report ID 0x54
          0x09, 0x02,        //   Usage (2)
          0x15, 0x00,        //   Logical Minimum 0
          0x26, 0xFF, 0x00,  //   Logical Maximum 255
          0x75, 0x08,        //   Report Size 8
          0x95, 0x0A,        //   Report Count 10
          0x81, 0x02,        //   Input (Data, Variable, Absolute)
          0xC0};
}

// A HID sensor compass (Compass 3D, report id 3): sensor state (8 bits), magnetic flux X/Y/Z
// (16 bits signed each), Compensated Magnetic North (16 bits, 0..35999, unit exponent -2,
// degrees); and a second input report, id 4, of one byte (another sensor of the device).
// Report 3 is 10 bytes with its id: the heading is at data bit 56.
inline std::vector<std::uint8_t> sensor_compass_descriptor(std::uint32_t heading_usage = 0x0475) {
  return {0x05, 0x20,                    // Usage Page (Sensors)
          0x09, 0x83,                    // Usage (Compass 3D)
          0xA1, 0x01,                    // Collection (Application)
          0x85, 0x03,                    //   Report ID 3
          0x0A, 0x01, 0x02,              //   Usage (0x0201 Sensor State)
          0x15, 0x00,                    //   Logical Minimum 0
          0x25, 0x06,                    //   Logical Maximum 6
          0x75, 0x08, 0x95, 0x01,        //   Report Size 8, Count 1
          0x81, 0x02,                    //   Input (Data, Variable)
          0x0A, 0x85, 0x04,              //   Usage (0x0485 Magnetic Flux X)
          0x0A, 0x86, 0x04,              //   Usage (Y)
          0x0A, 0x87, 0x04,              //   Usage (Z)
          0x16, 0x00, 0x80,              //   Logical Minimum -32768
          0x26, 0xFF, 0x7F,              //   Logical Maximum 32767
          0x75, 0x10, 0x95, 0x03,        //   Report Size 16, Count 3
          0x55, 0x0D,                    //   Unit Exponent -3
          0x81, 0x02,                    //   Input (Data, Variable)
          0x0A, static_cast<std::uint8_t>(heading_usage & 0xFF), static_cast<std::uint8_t>(heading_usage >> 8),
          0x15, 0x00,                    //   Logical Minimum 0
          0x27, 0x9F, 0x8C, 0x00, 0x00,  //   Logical Maximum 35999
          0x75, 0x10, 0x95, 0x01,        //   Report Size 16, Count 1
          0x55, 0x0E,                    //   Unit Exponent -2
          0x65, 0x14,                    //   Unit (degrees)
          0x81, 0x02,                    //   Input (Data, Variable)
          0xC0,                          // End Collection
          0x09, 0x73,                    // Usage (Accelerometer 3D)
          0xA1, 0x01,                    // Collection (Application)
          0x85, 0x04,                    //   Report ID 4
          0x0A, 0x01, 0x02,              //   Usage (Sensor State)
          0x75, 0x08, 0x95, 0x01,        //   Report Size 8, Count 1
          0x81, 0x02,                    //   Input
          0xC0};
}

// Report 3 of that descriptor.
inline std::vector<std::uint8_t> sensor_compass_report(std::uint16_t hundredths, std::int16_t x = 0,
                                                       std::int16_t y = 0, std::int16_t z = 0) {
  std::vector<std::uint8_t> r{0x03, 0x02};  // id, state "ready"
  for (std::int16_t v : {x, y, z}) {
    const auto u = static_cast<std::uint16_t>(v);
    r.push_back(static_cast<std::uint8_t>(u & 0xFF));
    r.push_back(static_cast<std::uint8_t>(u >> 8));
  }
  r.push_back(static_cast<std::uint8_t>(hundredths & 0xFF));
  r.push_back(static_cast<std::uint8_t>(hundredths >> 8));
  return r;
}

}  // namespace touchline::testing
