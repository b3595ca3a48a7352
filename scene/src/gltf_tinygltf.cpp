// tinygltf's implementation, compiled into cullkit::gltf rather than taken from libtinygltf.so.
// libdraco.so (linked for KHR_draco_mesh_compression) exports its own, different build of
// tinygltf's functions, so which shared library the dynamic linker bound cullkit's tinygltf calls
// to depended on link order (a crash inside tinygltf's parser when libdraco.so came first).
// Symbols defined in the executable always win, so every tinygltf call binds here. Same header and
// configuration as Debian's libtinygltf.so (images through Debian's libstb, never used: the
// loader installs its own image callback).
// stb's headers by their Debian path (no include directory exported), its code from -lstb.
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_INCLUDE_STB_IMAGE
#define TINYGLTF_NO_INCLUDE_STB_IMAGE_WRITE
#include <stb/stb_image.h>
#include <stb/stb_image_write.h>
#include <tiny_gltf.h>
