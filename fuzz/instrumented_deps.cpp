// The stb_image and tinyobjloader implementations, compiled with the fuzz build's instrumentation.
// Debian ships both as shared libraries built without it; definitions in the executable take
// precedence over the shared library's at dynamic link time, so rt_core's calls land here.
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

#define TINYOBJLOADER_IMPLEMENTATION
#include <tiny_obj_loader.h>
