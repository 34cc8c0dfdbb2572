# The Vulkan engine (placeholder until the engine issue lands).
add_library(mcgim_engine INTERFACE)
