#include "viewer_cli.h"

#include <cstdio>

namespace mcgim {

namespace {

// "AxB" (separator 'x' or 'X') or "A,B" (separator ','), both non-negative.
std::pair<int, int> parsePair(const std::string& s, char separator, const std::string& flag, const char* example) {
  int a = 0, b = 0;
  char sep = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &a, &sep, &b, &extra) != 3 ||
      (sep != separator && !(separator == 'x' && sep == 'X')) || a < 0 || b < 0)
    throw CLI::ValidationError(flag, s + ": expected e.g. " + example);
  return {a, b};
}

}  // namespace

void addViewerOptions(CLI::App& app, ViewerOptions& o, bool with_build_options) {
  app.add_option("FILE", o.file,
                 "MCGIM (.exr or .mcz), mesh or scene file (.json) to show (or drop one on the window)");
  app.add_option("--grid", o.grid, "show COLUMNSxROWS instances of FILE (e.g. 10x10), as a scene");
  app.add_option_function<std::string>(
         "--cull", [&o](const std::string& v) { o.cull = v == "on"; },
         "scenes: GPU culling of grid tiles outside the view or facing away, on | off (C toggles; default on)")
      ->check(CLI::IsMember({"on", "off"}));
  app.add_flag("--occlusion", o.occlusion, "scenes: also cull tiles hidden behind the depth of the frame before");
  app.add_option("--frames", o.frames, "render this many frames with the model shown, then exit (scripted run)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--screenshot", o.screenshot, "write the last frame (window with overlay) to this PNG");
  app.add_option("--orbit", o.orbit_deg, "scripted: turn the camera this many degrees of yaw over the frames");
  app.add_option_function<std::string>(
      "--up",
      [&o](const std::string& s) {
        auto up = parseUpAxis(s);
        if (!up) throw CLI::ValidationError("--up", s + ": expected +x, -x, +y, -y, +z or -z");
        o.up = *up;
      },
      "the model's up axis: +x -x +y -y +z -z (default: the one `mcgim build --up` recorded, else +y); U cycles it");
  app.add_option("--select-chart", o.select_chart, "select this chart (table, 3D and 2D highlight)");
  app.add_option_function<std::string>(
      "--pick", [&o](const std::string& s) { std::tie(o.pick_x, o.pick_y) = parsePair(s, ',', "--pick", "640,360"); },
      "scripted: click framebuffer pixel X,Y in the last frame to pick a chart");
  app.add_option_function<std::string>(
      "--resize",
      [&o](const std::string& s) {
        std::tie(o.resize_width, o.resize_height) = parsePair(s, 'x', "--resize", "800x600");
      },
      "scripted: resize the window to WxH a third of the way through");
  app.add_option("--drop", o.drop_file, "scripted: drop this file on the window halfway through (then wait for it)");
  app.add_option_function<std::string>(
      "--size",
      [&o](const std::string& s) {
        std::tie(o.width, o.height) = parsePair(s, 'x', "--size", "1280x720");
        if (o.width < 1 || o.height < 1) throw CLI::ValidationError("--size", s + ": the window needs an area");
      },
      "window size WxH (default 1280x720)");
  app.add_option("--mode", o.mode, "shaded | charts | normals | wireframe | seams")->capture_default_str();
  app.add_flag("!--no-vsync", o.vsync, "present with MAILBOX/IMMEDIATE instead of FIFO");
  app.add_option("--msaa", o.msaa, "multisample antialiasing: samples a pixel (1 = off; the device's largest up to N)")
      ->capture_default_str()
      ->check(CLI::IsMember({1, 2, 4, 8, 16}));
  app.add_flag("--validation", o.validation, "enable the Vulkan validation layers (messages make the exit code 1)");
  app.add_option("--device", o.device, "Vulkan device name substring (default: $MCGIM_DEVICE, else the ranking)");
  app.add_option("--psnr-samples", o.psnr_samples, "surface samples of the overlay's PSNR")->capture_default_str();
  app.add_flag("--draw-source", o.draw_source, "draw the source mesh as an ordinary indexed mesh (for timing)");
  app.add_option("--texture", o.texture, "the MCGIM's k× texture (mcgim texture): shown textured, toggle T");
  app.add_option_function<std::string>(
      "--lod",
      [&o](const std::string& s) {
        char extra = 0;
        if (s == "auto")
          o.level = -1;
        else if (std::sscanf(s.c_str(), "%d%c", &o.level, &extra) != 1 || o.level < 0)
          throw CLI::ValidationError("--lod", s + ": expected auto or a level number (0: the finest)");
      },
      "level of detail drawn: auto (the coarsest within one pixel, the default) or a level number");
  app.add_flag("--normal-map", o.normal_map,
               "shade with the normal maps beside the MCGIM (mcgim build --normal-map: STEM.normals<level>.png)");
  if (with_build_options) {
    app.add_option("--charts", o.build.chartify.charts, "requested number of charts")->capture_default_str();
    app.add_option("--budget", o.build.pack.budget, "upper bound on the number of samples")->capture_default_str();
  }
}

}  // namespace mcgim
