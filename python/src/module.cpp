// The _mcgim extension module: every concern's bindings; the mcgim package (python/mcgim/__init__.py)
// re-exports them with Python signatures and docstrings.
#include <memory>

#include "bindings.h"
#include "parallel.h"

#ifndef MCGIM_VERSION
#define MCGIM_VERSION "unknown"
#endif

namespace {

// The cap set_threads keeps for the process (none: every core).
std::unique_ptr<mcgim::ThreadLimit> thread_limit;

void setThreads(int threads) {
  if (threads < 0) throw pybind11::value_error("set_threads: threads must be 0 (every core) or more");
  thread_limit.reset();
  if (threads > 0) thread_limit = std::make_unique<mcgim::ThreadLimit>(threads);
}

}  // namespace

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
  m.def("set_threads", &setThreads, pybind11::arg("threads"),
        "Caps the threads of every parallel stage (0: every core); no result depends on it.");
  m.def("active_threads", &mcgim::activeThreads, "The threads a parallel stage may use now.");
}
