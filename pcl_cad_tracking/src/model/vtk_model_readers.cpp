// The model formats read by VTK's readers (PLY, OBJ, legacy VTK, VTP, VRML): the only model file that includes VTK
// headers. loadCadModel() reaches these readers only through its table of CadModelReader (cad_model_reader.h), after
// the checks of model_file_checks.h, and runs them in a child process (common/isolated_reader.h).

#include "vtk_model_readers.h"

#include <pcl/cad_tracking/common/input_error.h>
#include <pcl/cad_tracking/model/cad_model_io.h>

#include <Eigen/Core>

#include <vtkActor.h>
#include <vtkActorCollection.h>
#include <vtkAlgorithm.h>
#include <vtkCellArray.h>
#include <vtkCellArrayIterator.h>
#include <vtkCommand.h>
#include <vtkDataObject.h>
#include <vtkDataObjectTypes.h>
#include <vtkErrorCode.h>
#include <vtkExecutive.h>
#include <vtkGenericDataObjectReader.h>
#include <vtkMapper.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkOBJReader.h>
#include <vtkPLYReader.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataReader.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>
#include <vtkVRMLImporter.h>
#include <vtkXMLPolyDataReader.h>

#include <array>
#include <cctype>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace pcl {
namespace cad_tracking {
namespace detail {

namespace {

/** Collects VTK's error and warning messages of the objects it observes. Observing also keeps VTK from printing
 * them: an object with an observer for an event hands its message to the observer instead of the output window. */
class VtkMessageCollector : public vtkCommand
{
public:
  static VtkMessageCollector* New()
  {
    return new VtkMessageCollector;
  }

  void observe(vtkObject* object)
  {
    if (object == nullptr)
      return;
    object->AddObserver(vtkCommand::ErrorEvent, this);
    object->AddObserver(vtkCommand::WarningEvent, this);
  }

  void Execute(vtkObject*, unsigned long event_id, void* call_data) override
  {
    const std::string message = tidy(call_data != nullptr ? static_cast<const char*>(call_data) : "");
    (event_id == vtkCommand::ErrorEvent ? errors_ : warnings_).push_back(message);
  }

  bool hasErrors() const
  {
    return !errors_.empty();
  }

  /** The first error, else the first warning, for the message of an InputError; empty when VTK said nothing. */
  std::string firstMessage() const
  {
    if (!errors_.empty())
      return errors_.front();
    return warnings_.empty() ? std::string() : warnings_.front();
  }

private:
  /** VTK's text reads "ERROR: In <source file>, line N\nvtkSTLReader (0x55d0...): <message>\n\n"; the user needs
   * only the message. */
  static std::string tidy(std::string text)
  {
    if (text.compare(0, 7, "ERROR: ") == 0 || text.compare(0, 9, "Warning: ") == 0) {
      const std::size_t line_end = text.find('\n');
      text = line_end == std::string::npos ? std::string() : text.substr(line_end + 1);
    }
    const std::size_t pointer_end = text.find("): ");
    if (pointer_end != std::string::npos && text.find(" (0x") < pointer_end)
      text = text.substr(pointer_end + 3);
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back())))
      text.pop_back();
    // VTK quotes the offending content, which may be binary garbage; keep it short and printable.
    constexpr std::size_t max_length = 200;
    std::string printable;
    for (const char c : text.substr(0, max_length))
      printable.push_back(c == '\n'                                                                         ? ' '
                          : (static_cast<unsigned char>(c) < 0x20 || static_cast<unsigned char>(c) >= 0x7f) ? '?'
                                                                                                            : c);
    if (text.size() > max_length)
      printable += "...";
    return printable;
  }

  std::vector<std::string> errors_;
  std::vector<std::string> warnings_;
};

[[noreturn]] void
throwReadError(const std::string& path, const VtkMessageCollector& messages, const std::string& fallback)
{
  const std::string vtk_message = messages.firstMessage();
  throw InputError(path, 0, "cannot be read: " + (vtk_message.empty() ? fallback : vtk_message));
}

/** VTK's triangle filter, and our vertex map below, index the points by the ids in the cells without a check: an id
 * beyond the points (a corrupt file) is read out of bounds. Checked on what any reader produced. */
void
requirePointIdsInRange(vtkPolyData* polydata, const std::string& path, const std::string& where)
{
  const vtkIdType num_points = polydata->GetNumberOfPoints();
  if (static_cast<std::uint64_t>(num_points) > max_cad_model_points)
    throw InputError(path, 0,
                     where + "has " + std::to_string(num_points) + " points, more than " +
                         std::to_string(max_cad_model_points) + " (max_cad_model_points)");
  const std::array<std::pair<vtkCellArray*, const char*>, 4> sections = {{{polydata->GetVerts(), "vertex"},
                                                                          {polydata->GetLines(), "line"},
                                                                          {polydata->GetPolys(), "polygon"},
                                                                          {polydata->GetStrips(), "triangle strip"}}};
  for (const auto& [cells, name] : sections) {
    if (cells == nullptr)
      continue;
    if (static_cast<std::uint64_t>(cells->GetNumberOfCells()) > max_cad_model_cells)
      throw InputError(path, 0,
                       where + "has " + std::to_string(cells->GetNumberOfCells()) + " " + name + " cells, more than " +
                           std::to_string(max_cad_model_cells) + " (max_cad_model_cells)");
    vtkSmartPointer<vtkCellArrayIterator> cell = vtk::TakeSmartPointer(cells->NewIterator());
    vtkIdType index = 0;
    for (cell->GoToFirstCell(); !cell->IsDoneWithTraversal(); cell->GoToNextCell(), ++index) {
      vtkIdType size = 0;
      const vtkIdType* ids = nullptr;
      cell->GetCurrentCell(size, ids);
      for (vtkIdType k = 0; k < size; ++k)
        if (ids[k] < 0 || ids[k] >= num_points)
          throw InputError(path, 0,
                           where + std::string(name) + " " + std::to_string(index + 1) + " uses point id " +
                               std::to_string(ids[k]) + ", but there are " + std::to_string(num_points) +
                               " points (ids 0 to " + std::to_string(num_points - 1) + ")");
    }
  }
}

/** Runs a reader and returns its polydata; VTK's complaints become InputError. */
vtkSmartPointer<vtkPolyData>
readPolyData(vtkAlgorithm* reader, VtkMessageCollector& messages, const std::string& path)
{
  messages.observe(reader);
  messages.observe(reader->GetExecutive());
  reader->Update();
  if (messages.hasErrors())
    throwReadError(path, messages, "");
  if (reader->GetErrorCode() != vtkErrorCode::NoError)
    throw InputError(path, 0,
                     std::string("cannot be read: ") + vtkErrorCode::GetStringFromErrorCode(reader->GetErrorCode()));
  vtkPolyData* polydata = vtkPolyData::SafeDownCast(reader->GetOutputDataObject(0));
  if (polydata == nullptr) {
    const vtkDataObject* data = reader->GetOutputDataObject(0);
    throw InputError(path, 0,
                     std::string("holds a ") + (data != nullptr ? data->GetClassName() : "nothing") +
                         " where polygonal data (vtkPolyData) is needed");
  }
  return polydata;
}

/** Appends the triangles of `polydata` to `mesh`, each point mapped by `file_from_data` (file units, may be null)
 * and then scaled to metres. Only points that a triangle uses are kept. */
void
appendTriangles(vtkPolyData* polydata, const vtkMatrix4x4* file_from_data, double unit_scale_m_per_unit,
                VtkMessageCollector& messages, const std::string& path, const std::string& where, TriangleMesh& mesh)
{
  requirePointIdsInRange(polydata, path, where);
  vtkNew<vtkTriangleFilter> triangulate;
  messages.observe(triangulate);
  triangulate->SetInputData(polydata);
  triangulate->PassVertsOff();
  triangulate->PassLinesOff();
  triangulate->Update();
  if (messages.hasErrors())
    throwReadError(path, messages, "");
  vtkPolyData* triangles = triangulate->GetOutput();
  vtkPoints* points = triangles->GetPoints();
  vtkCellArray* polys = triangles->GetPolys();
  if (points == nullptr || polys == nullptr)
    return;

  Eigen::Matrix4d file_from_data_matrix = Eigen::Matrix4d::Identity();
  if (file_from_data != nullptr)
    for (int row = 0; row < 4; ++row)
      for (int col = 0; col < 4; ++col)
        file_from_data_matrix(row, col) = file_from_data->GetElement(row, col);

  std::vector<int> vertex_of_point(static_cast<std::size_t>(points->GetNumberOfPoints()), -1);
  const auto vertex = [&](vtkIdType point_id) {
    int& index = vertex_of_point[static_cast<std::size_t>(point_id)];
    if (index < 0) {
      double xyz[3];
      points->GetPoint(point_id, xyz);
      const Eigen::Vector4d point_file = file_from_data_matrix * Eigen::Vector4d(xyz[0], xyz[1], xyz[2], 1.0);
      const Eigen::Vector3d point_m = unit_scale_m_per_unit * point_file.head<3>() / point_file.w();
      if (!point_m.allFinite())
        throw InputError(path, 0, "point " + std::to_string(point_id) + " has a coordinate that is not finite");
      index = static_cast<int>(mesh.vertices_model_m.size());
      mesh.vertices_model_m.push_back(point_m.cast<float>());
    }
    return index;
  };
  vtkSmartPointer<vtkCellArrayIterator> cell = vtk::TakeSmartPointer(polys->NewIterator());
  for (cell->GoToFirstCell(); !cell->IsDoneWithTraversal(); cell->GoToNextCell()) {
    vtkIdType size = 0;
    const vtkIdType* ids = nullptr;
    cell->GetCurrentCell(size, ids);
    if (size != 3)
      continue; // the triangle filter leaves only triangles; anything else would be a degenerate remnant
    const int a = vertex(ids[0]), b = vertex(ids[1]), c = vertex(ids[2]);
    mesh.triangles.emplace_back(a, b, c);
  }
}

TriangleMesh
loadWithReader(vtkAlgorithm* reader, const std::string& path, double unit_scale_m_per_unit)
{
  vtkNew<VtkMessageCollector> messages;
  const vtkSmartPointer<vtkPolyData> polydata = readPolyData(reader, *messages, path);
  TriangleMesh mesh;
  appendTriangles(polydata, nullptr, unit_scale_m_per_unit, *messages, path, "", mesh);
  if (mesh.empty()) {
    // Some readers report unreadable content only as a warning, or only on the console (the legacy VTK reader's
    // "mismatch of datasize"), and return nothing.
    const std::string vtk_message = messages->firstMessage();
    throw InputError(path, 0,
                     "contains no triangles" +
                         (vtk_message.empty() ? std::string(" (a truncated or malformed file also reads as empty)")
                                              : " (VTK: " + vtk_message + ")"));
  }
  return mesh;
}

/** VTK's VRML parser keeps its state in globals, so two imports at once would corrupt each other. */
std::mutex&
vrmlImportMutex()
{
  static std::mutex mutex;
  return mutex;
}

} // namespace

TriangleMesh
readVrmlWithVtk(const std::string& path, double unit_scale_m_per_unit, const CadModelFileCheck&)
{
  const std::lock_guard<std::mutex> lock(vrmlImportMutex());
  vtkNew<VtkMessageCollector> messages;
  // The importer files its actors into a renderer of a render window and would create a window itself. Creating
  // one opens no display connection; only rendering would, and this window is never rendered.
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  window->AddRenderer(renderer);
  vtkNew<vtkVRMLImporter> importer;
  messages->observe(importer);
  importer->SetRenderWindow(window);
  importer->SetFileName(path.c_str());
  importer->Read();
  if (messages->hasErrors())
    throwReadError(path, *messages, "");

  TriangleMesh mesh;
  int shape = 0;
  vtkActorCollection* actors = renderer->GetActors();
  actors->InitTraversal();
  while (vtkActor* actor = actors->GetNextActor()) {
    vtkMapper* mapper = actor->GetMapper();
    if (mapper == nullptr)
      continue;
    if (vtkAlgorithm* source = mapper->GetInputAlgorithm()) {
      // Primitive nodes (Box, Sphere, ...) come from sources that have not run yet.
      messages->observe(source);
      messages->observe(source->GetExecutive());
      source->Update();
      if (messages->hasErrors())
        throwReadError(path, *messages, "");
    }
    vtkPolyData* polydata = vtkPolyData::SafeDownCast(mapper->GetInputDataObject(0, 0));
    if (polydata == nullptr)
      continue;
    // The actor's matrix holds the VRML Transform nodes around the shape, in file units.
    vtkNew<vtkMatrix4x4> file_from_shape;
    actor->GetMatrix(file_from_shape);
    ++shape;
    appendTriangles(polydata, file_from_shape, unit_scale_m_per_unit, *messages, path,
                    "shape " + std::to_string(shape) + ": ", mesh);
  }
  if (mesh.empty()) {
    const std::string vtk_message = messages->firstMessage();
    throw InputError(path, 0,
                     "contains no triangles (no shapes with faces)" +
                         (vtk_message.empty() ? "" : " (VTK: " + vtk_message + ")"));
  }
  return mesh;
}

TriangleMesh
readPlyWithVtk(const std::string& path, double unit_scale_m_per_unit, const CadModelFileCheck& check)
{
  vtkNew<vtkPLYReader> reader;
  reader->SetFileName(path.c_str());
  if (check.ascii_without_final_line_end) {
    std::ifstream stream(path, std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(stream)), std::istreambuf_iterator<char>());
    text.push_back('\n');
    reader->SetInputString(text);
    reader->ReadFromInputStringOn();
  }
  return loadWithReader(reader, path, unit_scale_m_per_unit);
}

TriangleMesh
readObjWithVtk(const std::string& path, double unit_scale_m_per_unit, const CadModelFileCheck&)
{
  vtkNew<vtkOBJReader> reader;
  reader->SetFileName(path.c_str());
  return loadWithReader(reader, path, unit_scale_m_per_unit);
}

TriangleMesh
readLegacyVtkWithVtk(const std::string& path, double unit_scale_m_per_unit, const CadModelFileCheck&)
{
  vtkNew<vtkPolyDataReader> reader;
  vtkNew<VtkMessageCollector> header_messages;
  header_messages->observe(reader);
  reader->SetFileName(path.c_str());
  if (!reader->IsFilePolyData()) {
    // The generic reader names what the file holds instead, so that an unstructured grid gets a clear message.
    vtkNew<vtkGenericDataObjectReader> generic;
    header_messages->observe(generic);
    generic->SetFileName(path.c_str());
    const int type = generic->ReadOutputType();
    if (type < 0)
      throwReadError(path, *header_messages, "not a legacy VTK file");
    throw InputError(path, 0,
                     std::string("holds a ") + vtkDataObjectTypes::GetClassNameFromTypeId(type) +
                         " where polygonal data (DATASET POLYDATA) is needed");
  }
  return loadWithReader(reader, path, unit_scale_m_per_unit);
}

TriangleMesh
readVtpWithVtk(const std::string& path, double unit_scale_m_per_unit, const CadModelFileCheck&)
{
  vtkNew<vtkXMLPolyDataReader> reader;
  vtkNew<VtkMessageCollector> xml_messages;
  // The XML reader parses through helper objects of its own; these hooks route their complaints to us too.
  reader->SetReaderErrorObserver(xml_messages);
  reader->SetParserErrorObserver(xml_messages);
  reader->SetFileName(path.c_str());
  try {
    return loadWithReader(reader, path, unit_scale_m_per_unit);
  } catch (const InputError&) {
    // The XML parser's own message says where the file breaks; prefer it to the reader's summary.
    if (!xml_messages->hasErrors())
      throw;
    throwReadError(path, *xml_messages, "");
  }
}

namespace {

/** Registers the readers with loadCadModel() when the vtk component is loaded (linked by the program, or loaded on
 * demand by loadCadModel() itself). */
const bool kRegistered = [] {
  registerCadModelReadFunction(".ply", &readPlyWithVtk);
  registerCadModelReadFunction(".obj", &readObjWithVtk);
  registerCadModelReadFunction(".vtk", &readLegacyVtkWithVtk);
  registerCadModelReadFunction(".vtp", &readVtpWithVtk);
  registerCadModelReadFunction(".wrl", &readVrmlWithVtk);
  registerCadModelReadFunction(".vrml", &readVrmlWithVtk);
  return true;
}();

} // namespace

} // namespace detail
} // namespace cad_tracking
} // namespace pcl
