// mcgim export MCGIM -o OUT.{ply,obj,gltf,glb}: the §3 reconstruction as an ordinary mesh.
#include <cstdio>

#include "cli.h"
#include "export.h"
#include "mcgim_file.h"

namespace mcgim::cli {

void addExport(CLI::App& app, Handler& handler) {
  auto* cmd = app.add_subcommand("export", "write the reconstruction of an MCGIM as PLY, OBJ, glTF or GLB");
  struct Args {
    std::string input, output;
    size_t level = 0;
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("MCGIM", a->input, "MCGIM file (.exr .mcz)")->required();
  cmd->add_option("-o,--output", a->output, "output mesh (.ply .obj .gltf .glb)")->required();
  cmd->add_option("--level", a->level, "level of detail to export (0: the finest)")->capture_default_str();
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      if (auto s = checkOutputPath(a->output, {a->input}); !s) return fail(s.error());
      auto levels = readMcgimLevels(a->input);
      if (!levels) return fail(levels.error());
      if (a->level >= levels->size())
        return fail(makeError(ErrorCode::BadUsage, a->input + ": no level " + std::to_string(a->level) + " (it has " +
                                                       std::to_string(levels->size()) + ")"));
      const GeometryImage* image = &(*levels)[a->level];
      if (auto s = exportReconstruction(*image, a->output); !s) return fail(s.error());
      std::printf("wrote %s\n", a->output.c_str());
      return 0;
    };
  });
}

}  // namespace mcgim::cli
