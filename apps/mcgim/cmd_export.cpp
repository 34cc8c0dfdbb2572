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
  };
  auto a = std::make_shared<Args>();
  cmd->add_option("MCGIM", a->input, "MCGIM file (.exr)")->required();
  cmd->add_option("-o,--output", a->output, "output mesh (.ply .obj .gltf .glb)")->required();
  cmd->callback([&handler, a] {
    handler = [a]() -> int {
      if (auto s = checkOutputPath(a->output, {a->input}); !s) return fail(s.error());
      auto image = readMcgim(a->input);
      if (!image) return fail(image.error());
      if (auto s = exportReconstruction(*image, a->output); !s) return fail(s.error());
      std::printf("wrote %s\n", a->output.c_str());
      return 0;
    };
  });
}

}  // namespace mcgim::cli
