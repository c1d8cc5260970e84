#pragma once
// The mirror model of a board's omnidirectional camera, as its sim backend's parameters
// describe it (model "omni": the unified sphere model; "cone": the traced cone mirror):
// one construction for the sim camera device that renders through it and for whatever
// reads distances from its image (`touchline calibrate omni`, the tests).

#include <optional>
#include <string>

#include "touchline/boards/board.hpp"
#include "touchline/hal/camera_model.hpp"

namespace touchline::boards {

struct OmniCameraModel {
  hal::OmniIntrinsics intrinsics;
  double viewpoint_height_m = 0.0;  // the mount's height: where the renderer starts the rays
};

// nullopt for a camera whose backend parameters name another model (a pinhole). Throws
// std::invalid_argument for a cone mirror that makes no ring image (hal's message).
std::optional<OmniCameraModel> omni_camera_model(const DeviceSpec& spec);

// The board's device `role` (by default the omni_camera). Throws std::invalid_argument
// naming the board file when it has no such device or the device is no omnidirectional
// camera.
OmniCameraModel omni_camera_model(const Board& board, const std::string& role = "omni_camera");

}  // namespace touchline::boards
