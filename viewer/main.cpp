// strata-view: the interactive viewer (one node).
#include <cstdio>

#include <CLI/CLI.hpp>

#include "viewer/viewer_app.hpp"

int main(int argc, char** argv) {
  CLI::App app{"strata-view: render a scene interactively through the strata pipeline"};
  strata::ViewerOptions o;
  std::string scene, size, screenshot;
  app.add_option("scene", scene, "scene file (TOML)")->required();
  app.add_option("--set", o.sets, "override a scene key, as for strata render")->type_name("KEY=VALUE");
  app.add_option("--size", size, "render (and window) size, e.g. 640x480; default: the scene's")->type_name("WxH");
  app.add_option("--frames", o.frames, "scripted run: this many frames at the scene's camera, then the screenshot, then exit");
  app.add_option("--screenshot", screenshot, "with --frames: where to write the fully refined image (PNG, and EXR beside it)");
  std::string window_shot, timings;
  app.add_option("--timings", timings, "with --frames: every finished frame's phases as JSON (reduced and full resolution)");
  app.add_option("--window-screenshot", window_shot, "with --frames: also write the window as shown, panel included (PNG)");
  app.add_option("--device", o.device, "Vulkan device: auto, an index, or part of its name");
  app.add_flag("--validation", o.validation, "the Vulkan validation layer; exit non-zero if it reports anything");
  CLI11_PARSE(app, argc, argv);
  try {
    o.scene_file = scene;
    o.screenshot = screenshot;
    o.window_shot = window_shot;
    o.timings = timings;
    if (!size.empty() && std::sscanf(size.c_str(), "%dx%d", &o.width, &o.height) != 2)
      throw std::runtime_error("--size " + size + ": expected WxH, e.g. 640x480");
    strata::ViewerApp viewer(o);
    return viewer.run();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "strata-view: error: %s\n", e.what());
    return 1;
  }
}
