// Reads a model file with Assimp as `cellar import` does (IFC spaces kept, triangulated) and prints
// what came back: `assimp_read FILE`. bench/ifc/run runs it on table4.ifc, an IFC4 file whose
// table is an IfcTriangulatedFaceSet, to show why IFC4 goes through IFC++ (modeler/ifc_reader.h).
#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <assimp/Importer.hpp>
#include <cstdio>

namespace {

unsigned CountNodes(const aiNode* node) {
  unsigned n = 1;
  for (unsigned i = 0; i < node->mNumChildren; ++i) n += CountNodes(node->mChildren[i]);
  return n;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: assimp_read FILE\n");
    return 2;
  }
  Assimp::Importer importer;
  importer.SetPropertyBool(AI_CONFIG_IMPORT_IFC_SKIP_SPACE_REPRESENTATIONS, false);
  const aiScene* scene = importer.ReadFile(argv[1], aiProcess_Triangulate);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    std::printf("assimp_read: %s: refused: %s\n", argv[1], importer.GetErrorString());
    return 1;
  }
  std::printf("assimp_read: %s: %u nodes, %u meshes\n", argv[1], CountNodes(scene->mRootNode),
              scene->mNumMeshes);
  return 0;
}
