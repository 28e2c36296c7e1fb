#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include <toml++/toml.h>

#include "core/camera.hpp"
#include "core/transfer_function.hpp"

namespace strata {

// The view as a scene that `strata render` reproduces: `scene` (mesh, background, [render]) with the image
// size, the camera and the transfer function (range and points, every value explicit) of the view. A mesh
// file's path is written absolute, so the file may be saved anywhere.
toml::table view_scene(const toml::table& scene, const CameraConfig& view, int width, int height, const TransferFunction& tf);
void write_view_scene(const std::filesystem::path& path, const toml::table& scene);
// Control points as a TOML array, every value to the last bit (for --set style edits).
std::string points_toml(const std::vector<ControlPoint>& points);

}  // namespace strata
