#pragma once
// Recording decorators: a device of the same HAL interface around the device a board's
// backend built. Every call passes through to it unchanged; each call that brings an
// input (encoders, a frame, a heading, the head's state, a range, a digital level or
// edges), each command to an output and each lifecycle step is handed to the Recorder
// with the caller's logical time, its arguments and its result or error. The device's
// health is the wrapped device's own.

#include <memory>

#include "touchline/hal/clock.hpp"
#include "touchline/hal/device.hpp"
#include "touchline/recording/recorder.hpp"

namespace touchline::recording {

// Wraps `inner` (any kind) as device `device_id` of `recorder`; `clock` gives the time
// of each call (the robot's logical clock).
std::unique_ptr<hal::Device> record_device(std::unique_ptr<hal::Device> inner, Recorder& recorder, int device_id,
                                           const hal::Clock& clock);

// The device a recording decorator wraps (a simulated camera the robot's monitor scores
// against the world); null for a device that is not one.
hal::Device* recorded_device(hal::Device* device);

}  // namespace touchline::recording
