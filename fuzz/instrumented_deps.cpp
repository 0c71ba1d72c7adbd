// The stb_image implementation, compiled with the fuzz build's instrumentation. Debian ships it as
// a shared library built without it; definitions in the executable take precedence over the
// shared library's at dynamic link time, so rt_image's calls land here.
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>
