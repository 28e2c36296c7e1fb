#pragma once
#include <filesystem>

#include "core/pipeline/pipeline.hpp"

namespace strata {

// Writes PREFIX.exr, PREFIX.png and PREFIX.json (DESIGN.md "Run record"), creating PREFIX's folder.
void write_run_outputs(const std::filesystem::path& prefix, const Pipeline& pipeline, const FrameResult& frame);

}  // namespace strata
