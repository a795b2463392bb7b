// tinygltf's implementation compiled from its header, for the sanitized and fuzzing builds
// only (CMakeLists.txt, SBVH_SANITIZE_ADDRESS / SBVH_FUZZ), so that AddressSanitizer and the
// fuzzer's coverage see into the parser of the files the loader reads. Its target leaves
// stb_image out (base/CMakeLists.txt).
#define TINYGLTF_IMPLEMENTATION
#define TINYGLTF_NO_EXTERNAL_IMAGE
#include <tiny_gltf.h>
