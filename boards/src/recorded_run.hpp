#pragma once
// The robot's side of --record and of a replay (src/recorded_run.cpp): a board's run
// described to its log, devices wrapped for recording or made from a log.

#include <memory>

#include "touchline/boards/board.hpp"
#include "touchline/boards/robot.hpp"
#include "touchline/hal/clock.hpp"
#include "touchline/recording/recorder.hpp"

namespace touchline::boards {

// The log of options.record_file, with the board, its field and the files it names
// stored in it. Throws RunError when the file cannot be written.
std::unique_ptr<recording::Recorder> open_recorder(const Board& board, const RunOptions& options, bool virtual_time);
// `device`, recorded as the board's device `spec`.
std::unique_ptr<hal::Device> record_device(recording::Recorder& recorder, const DeviceSpec& spec,
                                           std::unique_ptr<hal::Device> device, const hal::Clock& clock);
// The backend inside a recording device; null for any other device.
hal::Device* recorded_backend(hal::Device* device);
// The replay device of `role`. Throws RunError when the log has none.
std::unique_ptr<hal::Device> replay_device(recording::ReplaySession& session, const std::string& role,
                                           const hal::Clock& clock);
void begin_recording_or_replay(recording::Recorder* recorder, recording::ReplaySession* replay, hal::Timestamp t0);
// Writes the end of the run into the log and what went into it into the summary.
void finish_recording(recording::Recorder& recorder, RunSummary& summary);

}  // namespace touchline::boards
