#include "core/pipeline/run_record.hpp"

#include <fstream>

#include "core/error.hpp"

namespace strata {

void write_run_outputs(const std::filesystem::path& prefix, const Pipeline& pipeline, const FrameResult& frame) {
  if (prefix.has_parent_path()) std::filesystem::create_directories(prefix.parent_path());
  const std::string p = prefix.string();
  write_exr(p + ".exr", frame.image);
  write_png(p + ".png", frame.image, pipeline.scene().background);
  std::ofstream out(p + ".json");
  out << pipeline.run_record(frame).dump(2) << "\n";
  if (!out) throw Error(p + ".json: cannot write");
}

}  // namespace strata
