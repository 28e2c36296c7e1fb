#include "viewer/view_scene.hpp"

#include <cstdio>
#include <fstream>

#include "core/error.hpp"

namespace strata {

namespace {
toml::array vec3(const glm::dvec3& v) { return toml::array{v.x, v.y, v.z}; }
}  // namespace

toml::table view_scene(const toml::table& scene, const CameraConfig& view, int width, int height, const TransferFunction& tf) {
  toml::table t = scene;
  if (!t["image"].is_table()) t.insert_or_assign("image", toml::table{});
  toml::table& image = *t["image"].as_table();
  image.insert_or_assign("width", width);
  image.insert_or_assign("height", height);
  toml::table camera;
  camera.insert("target", vec3(*view.target));
  camera.insert("direction", vec3(view.direction));
  camera.insert("up", vec3(view.up));
  camera.insert("height", *view.height);
  t.insert_or_assign("camera", std::move(camera));
  toml::array points;
  for (const ControlPoint& p : tf.points()) points.push_back(toml::array{p.s, p.r, p.g, p.b, p.tau});
  t.insert_or_assign("transfer_function", toml::table{{"range", toml::array{tf.range_min(), tf.range_max()}}, {"points", std::move(points)}});
  return t;
}

std::string points_toml(const std::vector<ControlPoint>& points) {
  std::string text = "[";
  for (std::size_t i = 0; i < points.size(); ++i) {
    const ControlPoint& p = points[i];
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s[%.17g, %.17g, %.17g, %.17g, %.17g]", i ? ", " : "", p.s, p.r, p.g, p.b, p.tau);
    text += buf;
  }
  return text + "]";
}

void write_view_scene(const std::filesystem::path& path, const toml::table& scene) {
  std::ofstream out(path);
  out << "# A view saved by strata-view: `strata render` of this file shows what the window showed.\n" << scene << "\n";
  if (!out) throw Error(path.string() + ": cannot write the scene");
}

}  // namespace strata
