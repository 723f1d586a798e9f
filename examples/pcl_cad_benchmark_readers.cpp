// pcl_cad_benchmark_readers: what the defences of the file readers cost, side by side with the readers they replace
// or contain, alternating load by load so that both share the machine's state:
// - a 640 x 480 organized binary PCD read by loadOrganizedPcd() (our header check and our own body reader, which
//   replaced pcl::PCDReader after fuzzing found it corrupting its heap) and by pcl::PCDReader in this process;
// - a PLY model read by loadCadModel() (our check, then vtkPLYReader in a child process: common/isolated_reader.h,
//   so that a file VTK crashes on is an InputError) and by pcl::io::loadPolygonFilePLY() (vtkPLYReader in this
//   process).
// The frame is Castle-simu's first (a synthetic tilted plane when visp-images-data is missing), the models ViSP's
// Castle-simu model (written as PLY; a box when missing) and the Stanford bunny (written as PLY, when
// scripts/setup.sh has fetched it). Prints medians in milliseconds.
#include "benchmark_support.h"
#include "command_line.h"

#include <pcl/cad_tracking/io/depth_frame_io.h>
#include <pcl/cad_tracking/io/depth_sequence.h>
#include <pcl/cad_tracking/io/visp_castle_simu.h>
#include <pcl/cad_tracking/model/cad_model_io.h>
#include <pcl/cad_tracking/model/mesh_primitives.h>
#include <pcl/cad_tracking/simulation/benchmark_sequences.h>

#include <pcl/PolygonMesh.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/io/vtk_lib_io.h>
#include <pcl/point_types.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

using namespace pcl::cad_tracking;
using pcl::cad_tracking::benchmark::cpuModel;
using pcl::cad_tracking::benchmark::percentile;

namespace {

double
millisecondsOf(const std::function<void()>& work)
{
  const auto start = std::chrono::steady_clock::now();
  work();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

void
printRow(const std::string& what, const std::vector<double>& library_ms, const std::vector<double>& pcl_ms)
{
  const double library = percentile(library_ms, 0.5), pcl = percentile(pcl_ms, 0.5);
  std::printf("| %-32s | %10.2f | %10.2f | %6.2f |\n", what.c_str(), library, pcl, library / pcl);
}

} // namespace

int
main(int argc, char** argv)
{
  examples::CommandLine command_line(argc, argv, "pcl_cad_benchmark_readers");
  if (command_line.helpRequested()) {
    pcl::console::print_info("Cost of the library's file readers against PCL's: a 640 x 480 PCD frame (our reader\n"
                             "against pcl::PCDReader) and a PLY model (VTK in a child process against VTK in this\n"
                             "process), medians in ms.\n"
                             "Usage: %s [-loads N (default 40, at least 1)]\n"
                             "Unknown options, stray arguments and values that are not numbers are refused (exit 2).\n",
                             argv[0]);
    return 0;
  }
  try {
    int loads = 40;
    command_line.value("-loads", loads, examples::Quantity{"the number of loads", "40"}.atLeast(1));
    command_line.finish();

    char scratch_template[] = "/tmp/pcl_cad_benchmark_readers_XXXXXX";
    if (mkdtemp(scratch_template) == nullptr)
      throw std::runtime_error("cannot create a scratch folder in /tmp");
    const std::filesystem::path scratch(scratch_template);

    // The frame and the model to read.
    DepthFrame frame(640, 480);
    CameraIntrinsics intrinsics;
    TriangleMesh model;
    if (std::filesystem::exists(CastleSimuDataset::defaultRoot())) {
      const std::unique_ptr<DepthSequence> castle = openCastleSimuSequence();
      frame = castle->frame(0).depth;
      intrinsics = castle->intrinsics();
      model = loadCadModel(castle->modelParts());
    } else {
      intrinsics.width = 640;
      intrinsics.height = 480;
      intrinsics.fx = intrinsics.fy = 525.0;
      intrinsics.cx = 319.5;
      intrinsics.cy = 239.5;
      for (int v = 0; v < 480; ++v)
        for (int u = 0; u < 640; ++u)
          frame.at(u, v) = 1.0f + 0.0005f * static_cast<float>(u + v);
      model = makeBoxMesh(Eigen::Vector3d(-0.05, -0.05, -0.05), Eigen::Vector3d(0.05, 0.05, 0.05));
    }
    const std::string pcd = (scratch / "frame.pcd").string();
    const std::string ply = (scratch / "model.ply").string();
    saveOrganizedPcd(pcd, frame, intrinsics);
    saveMeshPly(ply, model);
    const bool have_bunny = std::filesystem::exists(defaultBunnyModelPath());
    const std::string bunny_ply = (scratch / "bunny.ply").string();
    std::size_t bunny_triangles = 0;
    if (have_bunny) {
      const TriangleMesh bunny = loadCadModel(defaultBunnyModelPath());
      bunny_triangles = bunny.numTriangles();
      saveMeshPly(bunny_ply, bunny);
    }

    std::vector<double> pcd_isolated, pcd_in_process, ply_isolated, ply_in_process, bunny_isolated, bunny_in_process;
    for (int i = 0; i < loads; ++i) {
      if (have_bunny) {
        bunny_isolated.push_back(millisecondsOf([&] { (void)loadCadModel(bunny_ply); }));
        bunny_in_process.push_back(millisecondsOf([&] {
          pcl::PolygonMesh mesh;
          if (pcl::io::loadPolygonFilePLY(bunny_ply, mesh) == 0)
            throw std::runtime_error("PCL cannot read " + bunny_ply);
        }));
      }
      pcd_isolated.push_back(millisecondsOf([&] { (void)loadOrganizedPcd(pcd); }));
      pcd_in_process.push_back(millisecondsOf([&] {
        pcl::PointCloud<pcl::PointXYZ> cloud;
        if (pcl::PCDReader().read(pcd, cloud) != 0)
          throw std::runtime_error("PCL cannot read " + pcd);
      }));
      ply_isolated.push_back(millisecondsOf([&] { (void)loadCadModel(ply); }));
      ply_in_process.push_back(millisecondsOf([&] {
        pcl::PolygonMesh mesh;
        if (pcl::io::loadPolygonFilePLY(ply, mesh) == 0)
          throw std::runtime_error("PCL cannot read " + ply);
      }));
    }
    const std::uintmax_t pcd_bytes = std::filesystem::file_size(pcd);
    std::filesystem::remove_all(scratch);

    std::printf("The library's readers against PCL's, medians of %d loads each, alternating, on %s\n\n", loads,
                cpuModel().c_str());
    std::printf("| %-32s | %10s | %10s | %6s |\n", "file", "library", "PCL", "ratio");
    std::printf("|%s|%s|%s|%s|\n", std::string(34, '-').c_str(), std::string(11, '-').append(":").c_str(),
                std::string(11, '-').append(":").c_str(), std::string(7, '-').append(":").c_str());
    printRow("PCD 640 x 480 binary, " + std::to_string(pcd_bytes / 1024) + " KiB", pcd_isolated, pcd_in_process);
    printRow("PLY (VTK in a child), " + std::to_string(model.numTriangles()) + " tri.", ply_isolated, ply_in_process);
    if (have_bunny)
      printRow("PLY (VTK in a child), " + std::to_string(bunny_triangles) + " tri.", bunny_isolated,
               bunny_in_process);
    return 0;
  } catch (const examples::UsageError& error) {
    return command_line.reportUsageError(error);
  } catch (const std::exception& error) {
    pcl::console::print_error("pcl_cad_benchmark_readers: %s\n", error.what());
    return 1;
  }
}
