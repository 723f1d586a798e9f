#pragma once

#include <pcl/cad_tracking/simulation/simulated_sequence.h>

#include <string>
#include <vector>

namespace pcl {
namespace cad_tracking {

/** \brief The simulated benchmark, in the order the docs report it:
 * - `seq1.1`, `seq1.2`, `seq1.3`: the first paper's Target 1 (a 1.5 x 1 m board carrying two pyramids, two half
 *   spheres and two boxes 10-12 cm high, on a floor the model lacks) and its Sequences 1.1-1.3 (Section 4.3.1): side
 *   to side with the whole target in view, then closer until range is lost; from the right half, closer, side to
 *   side; from the left half, closer with yaw from side to side, back and forth;
 * - `seq2.1`, `seq2.2`: Target 2, a dashboard whose CAD model lacks the steering wheel and gear stick and has a
 *   different middle console (Section 4.3.2);
 * - `seq3.1`: Target 3, a smooth curved wall with no change along the vertical (an extruded curve), right to left at
 *   constant distance (Section 4.3.3): the view that leaves ICP unconstrained vertically;
 * - `bunny`: the Stanford bunny (15 cm tall) on a table with a mug beside it, hand-held at 0.45-0.8 m, a box passing
 *   in front as a hand would;
 * - `castle`: ViSP's Castle-simu model on a table, hand-held at 0.5-0.75 m;
 * - `cube`: a 7 cm cube on a table beside a distractor box, hand-held at 0.4-0.6 m, alternating between views of
 *   three faces and of two (a translation along the edge between the two is then unconstrained). */
std::vector<std::string> benchmarkSequenceNames();

/** \brief The simulated scenes with several objects (SimulatedScene::objects), which makeBenchmarkSequence() and
 * makeBenchmarkSequences() also build but "all" leaves out (the docs' tables of benchmarkSequenceNames() stay as they
 * are):
 * - `objects3`: on a table, the Stanford bunny (15 cm), ViSP's castle (Castle-simu's model, 29 x 24 cm, 11 cm high)
 *   and an 8 cm cube (symmetric) standing 2 mm from the castle tower's right face, the bunny in front of the castle's
 *   left half, 3-4 mm from it; the camera sweeps at 0.55-0.8 m from the left (the cube partly hidden behind the
 *   tower) round the front (the bunny before the castle) to the right, about 5.6 s, and a box crosses in front of all
 *   three between 2.0 and 3.1 s as a hand would. The table is unmodelled; the objects' union is the scene's model. */
std::vector<std::string> benchmarkSceneNames();

/** \brief The two sensors every benchmark sequence is simulated with: kinect_v1 and realsense_d435. */
std::vector<DepthSensorPreset> benchmarkSensorPresets();

/** \brief Where the Stanford bunny (OBJ, npm package `bunny`, about 10 units tall, y up) is read from: the
 * environment variable PCL_CAD_TRACKING_BUNNY when set, else `datasets/bunny/bunny.obj` in the build folder, where
 * scripts/setup.sh puts it. */
std::string defaultBunnyModelPath();

/** \brief The spec of benchmark sequence `name` seen by `preset`'s sensor at its own intrinsics (640 x 480). The
 * camera path is the same for every preset; the frame count follows from the path's length at its mean speed
 * (0.25-0.4 m/s, 8-13 mm per frame, with faster segments), at 30 Hz.
 * \param[in] frame_scale multiplies the frame count (the path is travelled slower for > 1), for quick runs (< 1)
 * \throws std::invalid_argument for an unknown name; InputError when the bunny or the castle model is missing */
SimulatedSequenceSpec makeBenchmarkSequence(const std::string& name, DepthSensorPreset preset,
                                            double frame_scale = 1.0);

/** \brief The specs a command line names: `sequences` is "all" (benchmarkSequenceNames()) or comma-separated names of
 * benchmarkSequenceNames() and benchmarkSceneNames(), `sensors` is "benchmark" (benchmarkSensorPresets()) or
 * comma-separated preset names; every sequence with every sensor, sequences outermost. Every name is checked before any
 * spec is built. \throws std::invalid_argument naming an unknown sequence or sensor, or an empty list */
std::vector<SimulatedSequenceSpec> makeBenchmarkSequences(const std::string& sequences, const std::string& sensors,
                                                          double frame_scale = 1.0);

} // namespace cad_tracking
} // namespace pcl
