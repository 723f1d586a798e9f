#pragma once

// Private to the model loaders: our checks of the files that VTK's readers read (vtk_model_readers.cpp), one file
// per format (ply_file_check.cpp, vrml_file_check.cpp, obj_file_check.cpp, legacy_vtk_file_check.cpp,
// vtp_file_check.cpp). VTK's readers accept some broken files silently, flood the log with one warning per missing
// value (a truncated PLY) or even crash (VTK 9.1's PLY reader on a truncated binary file), and allocate from the
// counts in a file before reading its data. These checks run first, in the caller's process, and need no VTK;
// each throws InputError naming the file (and the line where the format has lines).

#include "cad_model_reader.h"

#include <string>

namespace pcl {
namespace cad_tracking {
namespace detail {

/** Verifies the PLY header and the whole body against it, the way VTK's reader will read it, since that reader
 * trusts both: it crashes on a face element without vertex_indices, indexes the vertex array with unchecked ids,
 * reads ASCII elements one line each into a 4096-byte buffer (a short line or a long one misaligns or overruns it)
 * and crashes on an ASCII file whose last line lacks its line end. */
CadModelFileCheck checkPlyFile(const std::string& path);

/** VTK's VRML parser (VTK 9.1) prints syntax errors to stderr instead of reporting them, and its importer ignores
 * the rotation of Transform nodes, which would silently misplace geometry. This scan catches what it can before
 * parsing: a missing VRML 2.0 header, binary content, unbalanced brackets (the usual sign of truncation), and any
 * rotation or scaleOrientation with a non-zero angle. */
void validateVrml(const std::string& path);

/** OBJ indices are 1-based, or negative: relative to the vertices defined so far (-1 the last). vtkOBJReader uses
 * them unchecked, so an index beyond the vertices (v), texture coordinates (vt) or normals (vn) is read out of
 * bounds. Checked per face, line and point statement with its line number. */
void validateObj(const std::string& path);

/** The legacy VTK format (`.vtk`) puts counts before data, and vtkPolyDataReader allocates from them before it reads
 * (POLYGONS 1000000000 1000000000 over 8 bytes of data: 3.8 GB) and trusts the point ids; the triangle filter then
 * reads out of bounds. This parses the geometry: the header, POINTS, the four cell sections (legacy "n size" layout
 * or VTK 5's OFFSETS / CONNECTIVITY), FIELD data and METADATA, and checks POINT_DATA and CELL_DATA counts; the
 * attribute arrays after those are sized by the point and cell counts, which are then known to be right. */
void validateLegacyVtk(const std::string& path);

/** vtkXMLPolyDataReader allocates from each Piece's NumberOfPoints and NumberOf{Verts,Lines,Strips,Polys} before
 * it reads the arrays; those counts are checked against the caps here. Ids are checked after reading
 * (requirePointIdsInRange), since the arrays may be base64 or compressed. */
void validateVtp(const std::string& path);

/** Whether `text` is a decimal number as C++ streams and VTK's lexers read one whole: [+-] digits, an optional
 * fraction, an optional exponent (".5" and "5." included); no hex, inf or nan. */
bool isDecimalNumber(const std::string& text);

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
