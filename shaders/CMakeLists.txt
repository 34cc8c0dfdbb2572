# GLSL compiled to SPIR-V at build time (the engine issue).
