#pragma once
// tinygltf as the scene reader uses it: compiled into stipple_scene (tiny_gltf_impl.cpp) under a
// private namespace, never linked from Debian's libtinygltf. Debian's libdraco exports the symbols
// of its own bundled, older tinygltf (different FsCallbacks and Model layouts); in a binary that
// loads libdraco before libtinygltf (stipple-worker) the dynamic linker bound TinyGLTF's calls to
// draco's copy and the loader freed a function pointer (munmap_chunk(): invalid pointer). Our own
// namespace leaves nothing for either library to interpose.
// Images are never decoded (the reader ignores them), so stb_image is left out.
#define tinygltf stipple_tinygltf
#ifndef TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE
#endif
#ifndef TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#endif
#ifndef TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#endif
#include <tiny_gltf.h>
