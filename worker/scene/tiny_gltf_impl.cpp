// The one translation unit that compiles tinygltf's implementation (see tiny_gltf_private.h).
#define TINYGLTF_IMPLEMENTATION
#include "scene/tiny_gltf_private.h"
