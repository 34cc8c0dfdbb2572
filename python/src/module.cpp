// The _mcgim extension module: every concern's bindings; the mcgim package (python/mcgim/__init__.py)
// re-exports them with Python signatures and docstrings.
#include "bindings.h"

#ifndef MCGIM_VERSION
#define MCGIM_VERSION "unknown"
#endif

PYBIND11_MODULE(_mcgim, m) {
  namespace mp = mcgim::python;
  m.doc() = "Multi-chart geometry images (Sander et al. 2003): the C++ builder, files, metrics and renderer";
  m.attr("__version__") = MCGIM_VERSION;
  mp::bindErrors(m);
  mp::bindMesh(m);
  mp::bindImage(m);
  mp::bindFiles(m);
  mp::bindBuild(m);
  mp::bindAnalysis(m);
  mp::bindRender(m);
}
