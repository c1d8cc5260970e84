#pragma once
// The [vision] section of a board file: where the colour table comes
// from (a trained table file, or H,S boxes per colour), the sampling and filter settings,
// and which features the camera task looks for. With the camera role's lens (its
// calibration file, or hfov_deg) and mount, it makes the camera task's FramePipeline.

#include <string>
#include <vector>

#include "touchline/boards/board.hpp"
#include "touchline/boards/diagnostics.hpp"
#include "touchline/boards/schema.hpp"
#include "touchline/hal/camera_model.hpp"
#include "touchline/vision/colour_table.hpp"
#include "touchline/vision/frame_pipeline.hpp"

namespace touchline::boards {

const std::vector<ParamSpec>& vision_keys();

// The checks that need the whole board (called by the loader when the board has a camera
// task): a table source, the files it names, the camera's format, the features' colours.
void check_vision(const Board& board, Diagnostics& diagnostics);

// The colour table the board names; throws BoardError naming the file and the fault.
vision::ColourTable vision_table(const Board& board);
// The lens the camera `role` is calibrated with: its calibration file, or a distortion-free
// lens of its hfov_deg. Throws BoardError naming the file and the fault.
hal::CameraIntrinsics vision_camera(const Board& board, const std::string& role);
// The pipeline's configuration for the camera `role`; throws BoardError.
vision::FramePipelineConfig vision_pipeline_config(const Board& board, const std::string& role);

}  // namespace touchline::boards
