// loadCadModel() on one format, chosen at build time by FUZZ_EXTENSION (".ply", ".obj", ".stl", ".vtk", ".vtp",
// ".wrl", ".cao"): the reader is picked by the file's extension, so the input is written to a scratch file of that
// extension and loaded from there.
#include "fuzz_common.h"

#include <pcl/cad_tracking/model/cad_model_io.h>

#include <cstdint>
#include <string>

#ifndef FUZZ_EXTENSION
#error "FUZZ_EXTENSION (e.g. \".ply\") must be defined"
#endif

namespace fuzz = pcl_cad_tracking_fuzz;

extern "C" int
LLVMFuzzerInitialize(int*, char***)
{
  // .cao inputs may load() other files relative to their own folder: give them the include targets of the seeds
  // (test/data/models/includes/assembly.cao -> parts/, ViSP's chateau.cao -> chateau_parts/).
  if (std::string(FUZZ_EXTENSION) == ".cao") {
    fuzz::copyFolderIntoScratch(PCL_CAD_TRACKING_FUZZ_SOURCE_DIR "/test/data/models/includes/parts", "parts");
    fuzz::copyFolderIntoScratch("/usr/share/visp-images-data/ViSP-images/mbt-depth/Castle-simu/Models/chateau_parts",
                                "chateau_parts");
  }
  return 0;
}

extern "C" int
LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string path = fuzz::writeScratchFile(std::string("model") + FUZZ_EXTENSION, data, size);
  fuzz::expectInputErrors([&] {
    const pcl::cad_tracking::TriangleMesh mesh = pcl::cad_tracking::loadCadModel(path);
    (void)mesh;
  });
  return 0;
}
