#pragma once

// Private to the model loaders: the interface through which loadCadModel() (io component) reaches the readers of
// other projects (VTK's, vtk_model_readers.cpp in the vtk component). loadCadModel() holds a table of CadModelReader
// keyed by extension with our checks of each format; the readers themselves register from the vtk component when it
// is loaded (registerCadModelReadFunction), so that io links no VTK, while the checks and the isolation of the read
// stay with loadCadModel().

#include <pcl/cad_tracking/model/triangle_mesh.h>

#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** \brief What our checks of a file found that its reader must know. */
struct CadModelFileCheck
{
  /** An ASCII PLY whose last line lacks its line end, on which VTK's PLY reader crashes: the reader is given the
   * text with the line end added. */
  bool ascii_without_final_line_end = false;
};

/** \brief One model format read by another project's reader. */
struct CadModelReader
{
  /** The file extension, lower case with its dot (".ply"). */
  const char* extension;
  /** The reader, as error messages of the isolated read name it ("VTK's PLY reader"). */
  const char* reader_name;
  /** Our checks of what the reader trusts (model_file_checks.h); run in the caller's process, before `read`. */
  CadModelFileCheck (*check)(const std::string& path);
};

/** \brief The reader itself, vertices scaled to metres; run in a child process (common/isolated_reader.h), so that a
 * crash or hang of the reader on a file the checks did not foresee ends as an InputError. */
using CadModelReadFunction = TriangleMesh (*)(const std::string& path, double unit_scale_m_per_unit,
                                              const CadModelFileCheck& check);

/** \brief Makes `read` the reader loadCadModel() uses for `extension` (lower case, with its dot); called by the vtk
 * component's static initializer. */
void registerCadModelReadFunction(const char* extension, CadModelReadFunction read);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
