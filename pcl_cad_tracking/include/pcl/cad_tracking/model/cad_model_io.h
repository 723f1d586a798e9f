#pragma once

#include <pcl/cad_tracking/model/triangle_mesh.h>

#include <Eigen/Geometry>

#include <cstdint>
#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

// Caps of the CAD model readers. Counts in a file's header decide what VTK allocates, and .cao includes multiply;
// these bound what a corrupt or hostile file can cost, and are checked before VTK sees the file where the format
// allows (see loadCadModel()). Models for real-time tracking have thousands to a few hundred thousand triangles.

/** \brief Largest model file any reader opens, in bytes (1 GiB: a binary PLY of 20 million triangles). */
constexpr std::uint64_t max_cad_model_file_bytes = std::uint64_t{1} << 30;

/** \brief Most points a model file may declare (2^24 = 16.7 million; 400 MB as VTK's double points). */
constexpr std::uint64_t max_cad_model_points = std::uint64_t{1} << 24;

/** \brief Most cells (faces, polygons, strips, lines, vertices) a model file may declare, 2^24. */
constexpr std::uint64_t max_cad_model_cells = std::uint64_t{1} << 24;

/** \brief Longest line of an ASCII PLY, in bytes without its line end: VTK's PLY reader reads lines into a 4096-byte
 * buffer and splits longer ones, which misaligns the values that follow. */
constexpr std::size_t max_ply_ascii_line_bytes = 4094;

/** \brief Most .cao files one loadCaoModel() call parses, counting a file once per load() that reaches it. Includes
 * can fan out: 30 files that each load the next twice would parse 2^30 files. */
constexpr std::uint64_t max_cao_file_loads = 4096;

/** \brief Deepest chain of .cao includes (a loads b loads c ...); guards the stack where the cycle check cannot see
 * a cycle (ever new symbolic links). */
constexpr std::size_t max_cao_include_depth = 64;

/** \brief Most triangles a .cao model may have with all its includes (2^24). */
constexpr std::uint64_t max_cao_triangles = std::uint64_t{1} << 24;

/** \brief One file of a composite CAD model and where it sits in the model frame. */
struct CadModelPart
{
  std::string path; ///< the CAD file; any format loadCadModel(const std::string&, double) reads
  /** \brief Placement of the part in the model frame; translation in metres. Applied after the unit scale. */
  Eigen::Isometry3d model_from_part = Eigen::Isometry3d::Identity();
  /** \brief Metres per file unit, e.g. 0.001 for a CAD file in millimetres. Applied before the placement. */
  double unit_scale_m_per_unit = 1.0;
};

/** \brief Loads a CAD model as triangles in metres, choosing the reader by the file extension (case-insensitive).
 *
 * Supported: `.ply`, `.stl` (ASCII or binary), `.obj`, `.vtk` (legacy VTK polydata), `.vtp` (VTK XML polydata),
 * `.wrl`/`.vrml` (VRML 2.0) and `.cao` (ViSP, see loadCaoModel()). Polygons and triangle strips become triangles;
 * points and lines are dropped because they have no surface. Only vertices that some triangle uses are kept, so
 * stray points do not widen the bounds. The winding of the file is kept. The unit scale applies to the whole file,
 * the translations inside it (VRML Transform, .cao load()) included.
 *
 * Files are checked in our own code before VTK reads them, because VTK 9.1 silently drops the tail of a truncated
 * binary STL, allocates from counts in a header before it reads the data, and reads out of bounds (crashes) on point
 * ids beyond the point count. Such files are InputErrors here, naming the line (text formats) or byte offset (binary
 * PLY) where it applies:
 *  - every format: a file larger than max_cad_model_file_bytes, a point id of a face that is negative or not below
 *    the point count (checked again on what VTK read, before it is triangulated), more points or cells than
 *    max_cad_model_points / max_cad_model_cells;
 *  - PLY: the whole body is verified against the header (counts, list lengths, values, and in ASCII one element per
 *    line of at most max_ply_ascii_line_bytes, as VTK reads it); a `face` element needs a `vertex_indices` list and
 *    a `vertex` element x, y and z. A last line without its line end, on which VTK's reader crashes, is accepted:
 *    the reader is given the text with the line end added;
 *  - OBJ: face, line and point indices (1-based, or negative relative ones) against the vertices of the file;
 *  - legacy VTK: the header, POINTS, the cell sections (VERTICES, LINES, POLYGONS, TRIANGLE_STRIPS, legacy or
 *    OFFSETS / CONNECTIVITY layout) and FIELD data are parsed, counts checked against the caps and the data, ids
 *    against the point count, and POINT_DATA / CELL_DATA counts against the points and cells;
 *  - VTP: the NumberOfPoints / NumberOf{Verts,Lines,Strips,Polys} of each Piece against the caps.
 * After the checks, VTK's reader (PLY, OBJ, legacy VTK, VTP, VRML) runs in a child process of the caller's (one
 * fork per file, its cost measured in docs/RELIABILITY.md): fuzzing keeps finding files that pass every check and crash VTK's readers in
 * their own code, and there such a crash, a hang past 60 s (plus 2 s per MB) or an allocation beyond the caller's
 * address space plus 4 GiB ends as an InputError naming the file and the reader (docs/RELIABILITY.md). STL and .cao
 * files are read by the library itself.
 *
 * VRML: each shape is placed by its Transform nodes. VTK 9.1's importer ignores Transform rotations (and center
 * and scaleOrientation) and applies translation and scale in the order they are written, so files where that would
 * misplace geometry (a non-zero rotation, a translation written after a non-unit scale, a non-zero center with a
 * scale) are refused with the line number rather than loaded wrongly. Loading needs no display: the importer fills
 * a render window that is never rendered. Each import runs in its own child process, so VTK's VRML parser, which
 * keeps global state, never sees two files at once. It reports syntax errors only on stderr.
 *
 * \param[in] path the CAD file
 * \param[in] unit_scale_m_per_unit metres per file unit (0.001 for millimetres); must be positive and finite
 * \return the model, vertices in metres in the file's frame; never empty
 * \throws InputError when the file is missing, empty, a directory, unreadable, of an unsupported extension,
 *         malformed, truncated, or holds no triangles, and when the unit scale is not positive and finite */
TriangleMesh loadCadModel(const std::string& path, double unit_scale_m_per_unit = 1.0);

/** \brief Loads a composite model: every part is read, scaled by its own unit scale, then placed by its
 * `model_from_part`, and all are concatenated (shared vertices are not merged).
 * \param[in] parts the parts; at least one
 * \throws InputError for an empty list, a non-finite placement, or any part that loadCadModel() rejects */
TriangleMesh loadCadModel(const std::vector<CadModelPart>& parts);

/** \brief Writes a mesh as a binary little-endian PLY file (float vertices in metres, int triangle lists), which
 * loadCadModel() reads back exactly.
 * \throws InputError naming the file when it cannot be written, std::invalid_argument for an empty mesh */
void saveMeshPly(const std::string& path, const TriangleMesh& mesh);

/** \brief Reads a ViSP model-based tracker `.cao` file (format "V1").
 *
 * Layout, one item per line, `#` starting a comment anywhere (outside the quotes of a load() path):
 *  - the header `V1`;
 *  - any number of `load("relative/or/absolute.cao")` lines, resolved against the directory of the including file.
 *    Each may carry a placement of the included model in the including one, as ViSP accepts it:
 *    `load("part.cao", t=[x; y; z], tu=[rx; ry; rz])`, where t is in file units and tu is a theta-u rotation
 *    vector (axis times angle) in radians, or in degrees for values followed by `deg`; `,` may replace `;`.
 *    A point p of the included file lands at R(tu) p + t. Include cycles are errors;
 *  - 3D points: a count, then `x y z` lines (file units);
 *  - 3D segments: a count, then `i j` lines (point indices, 0-based);
 *  - faces from segments: a count, then `n s1 ... sn` lines; the n segments must chain into one closed loop,
 *    which is walked starting from s1 in the direction s1 is written;
 *  - faces from points: a count, then `n p1 ... pn` lines, points in order around the face;
 *  - cylinders: a count, then `p1 p2 radius` lines, the axis from point p1 to p2;
 *  - circles: a count, then `radius centre p1 p2` lines, the disc lying in the plane through the three points.
 *
 * Trailing `key=value` attributes on segment, face, cylinder and circle lines (`name=tower_front`, `useLod=true`)
 * are ignored. The cylinder and circle sections may be missing at the end of the file, as in older ViSP files.
 *
 * Faces are triangulated by ear clipping in their best-fit plane, so concave faces (like the floor of ViSP's
 * castle model) stay inside their outline; a face of n points gives n - 2 triangles. Cylinders are tessellated as
 * their side surface only (ViSP models their caps, if at all, as circles) with 32 quads, i.e. 64 triangles; circles
 * as a disc of 32 triangles. Both face away from the axis / along (p1 - centre) x (p2 - centre). Segments that
 * bound no face are edges only and add no triangles.
 *
 * \param[in] path the `.cao` file
 * \param[in] unit_scale_m_per_unit metres per file unit; must be positive and finite
 * \return the model with its includes, vertices in metres; never empty
 * Bounds: at most max_cao_file_loads file parses (a file loaded twice counts twice), max_cao_include_depth nested
 * includes and max_cao_triangles triangles in all; point coordinates must lie within float range (they are stored
 * as float), also after the unit scale and the load() placements.
 *
 * \throws InputError naming the file and the 1-based line for malformed content (missing `V1`, non-numeric
 *         tokens, counts larger than the lines that follow, indices out of range, faces of fewer than three points,
 *         segments that do not close, degenerate cylinders or circles, include cycles, a missing included file,
 *         a coordinate beyond float range, a load() beyond the caps above), and
 *         naming the file for a missing, empty or unreadable file or one that holds no triangles */
TriangleMesh loadCaoModel(const std::string& path, double unit_scale_m_per_unit = 1.0);

/** \brief Parses a command-line description of a model part.
 *
 * Grammar: `PATH` or `PATH@FIELD` or `PATH@FIELD@FIELD`, where each FIELD is either
 *  - a placement `model_from_part` as 16 comma-separated numbers, the 4x4 homogeneous matrix in row-major order
 *    with the translation in metres, e.g. `tower.stl@1,0,0,0.25,0,1,0,0,0,0,1,0,0,0,0,1`; the last row must be
 *    `0,0,0,1` and the upper-left 3x3 a rotation to 1e-4 (it is re-orthonormalised, so 4-digit values suffice); or
 *  - `scale=S`, the unit scale in metres per file unit, e.g. `bracket.ply@scale=0.001`.
 * Each kind of field may appear at most once. The path ends at the first `@`; use CadModelPart directly for
 * paths that contain one. The file itself is not opened here.
 *
 * \param[in] spec the description
 * \return the part; identity placement and unit scale 1 where not given
 * \throws InputError (whose path is the whole spec) for an empty path, a malformed field, a matrix that is not a
 *         rigid transform, or a scale that is not positive and finite */
CadModelPart parseCadModelPart(const std::string& spec);

} // namespace cad_tracking
} // namespace pcl
