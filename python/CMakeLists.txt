# The Python module `mcgim` (pybind11, Debian's pybind11-dev): ${CMAKE_BINARY_DIR}/python/mcgim/ holds _mcgim and
# the package's __init__.py, so PYTHONPATH=${CMAKE_BINARY_DIR}/python imports it from the build tree; setup.py
# (pip install .) builds this target and packs the same two files.
# Debian's python3-numpy and python3-pytest belong to /usr/bin/python3: it is preferred to other interpreters on
# PATH (pyenv shims) unless one is named (-DPython_EXECUTABLE=..., as setup.py does).
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for")
endif()
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

set(MCGIM_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/mcgim)
pybind11_add_module(_mcgim src/module.cpp src/errors.cpp src/mesh.cpp src/image.cpp src/files.cpp src/build.cpp
  src/analysis.cpp src/render.cpp)
target_include_directories(_mcgim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(_mcgim PRIVATE mcgim_builder mcgim_engine nlohmann_json::nlohmann_json)
target_compile_definitions(_mcgim PRIVATE MCGIM_VERSION="${PROJECT_VERSION}")
set_target_properties(_mcgim PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MCGIM_PYTHON_PACKAGE_DIR})
mcgim_warnings(_mcgim)
configure_file(mcgim/__init__.py ${MCGIM_PYTHON_PACKAGE_DIR}/__init__.py COPYONLY)

if(MCGIM_BUILD_TESTS)
  # pytest on the build tree's package; the Vulkan tests run on whatever VK_DRIVER_FILES names (run.sh: lavapipe).
  set(MCGIM_PYTEST_ENV PYTHONPATH=${CMAKE_BINARY_DIR}/python MCGIM_ASSETS=${PROJECT_SOURCE_DIR}/assets)
  if(TARGET mcgim)
    list(APPEND MCGIM_PYTEST_ENV MCGIM_EXE=$<TARGET_FILE:mcgim>)
  endif()
  add_test(NAME Python.Pytest
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(Python.Pytest PROPERTIES ENVIRONMENT "${MCGIM_PYTEST_ENV}" TIMEOUT 900)
  # pip install of the source tree into a fresh venv, reusing this build directory (setup.py MCGIM_CMAKE_BUILD_DIR).
  add_test(NAME Python.PipInstall
    COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/pip_install_check.py ${PROJECT_SOURCE_DIR}
      ${CMAKE_BINARY_DIR})
  set_tests_properties(Python.PipInstall PROPERTIES ENVIRONMENT "MCGIM_ASSETS=${PROJECT_SOURCE_DIR}/assets"
    TIMEOUT 600 RESOURCE_LOCK mcgim_python_source_tree)
  set_tests_properties(Python.Pytest PROPERTIES RESOURCE_LOCK mcgim_python_source_tree)
endif()
