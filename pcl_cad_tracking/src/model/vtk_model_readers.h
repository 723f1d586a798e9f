#pragma once

// Private to the model loaders: the formats VTK's readers read, one entry point per format (vtk_model_readers.cpp,
// the only model source that needs VTK). Each takes a file our checks (model_file_checks.h) passed and returns its
// triangles, vertices multiplied by `unit_scale_m_per_unit`, or throws InputError naming the file with VTK's message
// (or "contains no triangles"). Polygons and strips are triangulated; points and lines are dropped; only vertices a
// triangle uses are kept. loadCadModel() calls them only through its CadModelReader table, in a child process.

#include "cad_model_reader.h"

#include <pcl/cad_tracking/model/triangle_mesh.h>

#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** \brief PLY through vtkPLYReader; `check.ascii_without_final_line_end` makes it read the text with a line end
 * added. */
TriangleMesh readPlyWithVtk(const std::string& path, double unit_scale_m_per_unit, const CadModelFileCheck& check);

/** \brief OBJ through vtkOBJReader. */
TriangleMesh readObjWithVtk(const std::string& path, double unit_scale_m_per_unit, const CadModelFileCheck& check);

/** \brief Legacy VTK (.vtk) polydata through vtkPolyDataReader; another dataset type is an InputError naming it. */
TriangleMesh readLegacyVtkWithVtk(const std::string& path, double unit_scale_m_per_unit,
                                  const CadModelFileCheck& check);

/** \brief VTK XML polydata (.vtp) through vtkXMLPolyDataReader, its XML parser's messages preferred. */
TriangleMesh readVtpWithVtk(const std::string& path, double unit_scale_m_per_unit, const CadModelFileCheck& check);

/** \brief VRML 2.0 through vtkVRMLImporter, each shape placed by its Transform nodes (in file units, before the
 * scale). Imports are serialised: VTK's VRML parser keeps its state in globals. */
TriangleMesh readVrmlWithVtk(const std::string& path, double unit_scale_m_per_unit, const CadModelFileCheck& check);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
