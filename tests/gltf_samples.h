// The glTF 2.0 files of Debian's assimp-testmodels package that the tests read in place (never
// copied into the repository): Khronos samples and deliberately malformed files.
#pragma once

#include <filesystem>

namespace sel::test {

inline const std::filesystem::path kGltfSamples = "/usr/share/assimp/models/glTF2";

// Tests that need the samples start with this: skipped, naming the package, when it is absent.
#define SELECTIVE_NEED_GLTF_SAMPLES()                                              \
  if (!std::filesystem::is_directory(sel::test::kGltfSamples))                     \
  GTEST_SKIP() << sel::test::kGltfSamples                                          \
               << " is missing: install Debian's assimp-testmodels package (bash " \
                  ".ci/install-deps.sh does)"

// Each must be refused with a message that starts with its path (exit code 2 in the CLI).
inline constexpr const char* kMalformedGltf[] = {
    "IndexOutOfRange/IndexOutOfRange.gltf",
    "IndexOutOfRange/AllIndicesOutOfRange.gltf",
    "MissingBin/BoxTextured.gltf",
    "RecursiveNodes/RecursiveNodes.gltf",
    "SchemaFailures/sceneWrongType.gltf",
    "wrongTypes/badArray.gltf",
    "wrongTypes/badExtension.gltf",
    "wrongTypes/badNumber.gltf",
    "wrongTypes/badObject.gltf",
    "wrongTypes/badString.gltf",
    "wrongTypes/badUint.gltf",
    "BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb",
    "IncorrectVertexArrays/Cube.gltf",
    "TestNoRootNode/NoScene.gltf",
    "TestNoRootNode/SceneWithoutNodes.gltf",
    "draco/2CylinderEngine.gltf",
    "BoxTextured-glTF-techniqueWebGL/BoxTextured.gltf",
};

// The three forms of one box: .gltf with .bin and .png beside it, .glb, and data URIs.
inline constexpr const char* kBoxTexturedForms[] = {
    "BoxTextured-glTF/BoxTextured.gltf",
    "BoxTextured-glTF-Binary/BoxTextured.glb",
    "BoxTextured-glTF-Embedded/BoxTextured.gltf",
};

}  // namespace sel::test
