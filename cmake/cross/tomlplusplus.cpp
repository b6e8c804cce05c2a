// toml++'s implementation for a cross build (cmake/cross/packages.cmake): its documented
// one-file mode, the headers with TOML_HEADER_ONLY=0 everywhere and TOML_IMPLEMENTATION here.
#define TOML_IMPLEMENTATION
#include <toml++/toml.h>
